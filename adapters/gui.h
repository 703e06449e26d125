/* emofap adapters: a thin C interface over GLFW + OpenGL 3 + Dear ImGui (Debian libimgui-dev
 * 1.86 with its GLFW/OpenGL3 backends). Only adapters/ and annotator/ include this header.
 *
 * One window per process. The functions are 1:1 wrappers of the ImGui calls of the same
 * name (ef_gui_button = ImGui::Button, ...) unless their comment says otherwise. Functions
 * that can fail return 0 or a negative EF_ERR_* code with the message set; every C++ body
 * catches all exceptions. Colours are 0xAABBGGRR (ImGui's IM_COL32 order); use EF_GUI_RGBA.
 * Keys are GLFW key codes (EF_GUI_KEY_*); printable keys are their upper-case ASCII. */
#ifndef EF_ADAPTERS_GUI_H
#define EF_ADAPTERS_GUI_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define EF_GUI_RGBA(r, g, b, a) \
    ((uint32_t)(r) | ((uint32_t)(g) << 8) | ((uint32_t)(b) << 16) | ((uint32_t)(a) << 24))

enum {
    EF_GUI_KEY_SPACE = 32, EF_GUI_KEY_SLASH = 47, EF_GUI_KEY_MINUS = 45, EF_GUI_KEY_EQUAL = 61,
    EF_GUI_KEY_0 = 48,
    EF_GUI_KEY_ESCAPE = 256, EF_GUI_KEY_ENTER = 257, EF_GUI_KEY_TAB = 258,
    EF_GUI_KEY_BACKSPACE = 259, EF_GUI_KEY_DELETE = 261,
    EF_GUI_KEY_RIGHT = 262, EF_GUI_KEY_LEFT = 263, EF_GUI_KEY_DOWN = 264, EF_GUI_KEY_UP = 265,
    EF_GUI_KEY_PAGE_UP = 266, EF_GUI_KEY_PAGE_DOWN = 267, EF_GUI_KEY_HOME = 268, EF_GUI_KEY_END = 269,
    EF_GUI_KEY_F1 = 290, EF_GUI_KEY_F2 = 291, EF_GUI_KEY_F3 = 292, EF_GUI_KEY_F12 = 301,
    EF_GUI_KEY_KP_ADD = 334, EF_GUI_KEY_KP_SUBTRACT = 333,
};
enum { EF_GUI_MOD_SHIFT = 1, EF_GUI_MOD_CTRL = 2, EF_GUI_MOD_ALT = 4 };

/* Window flags for ef_gui_begin_window (a subset of ImGuiWindowFlags, same meaning). */
enum {
    EF_GUI_WIN_NO_TITLE = 1 << 0,
    EF_GUI_WIN_NO_RESIZE = 1 << 1,
    EF_GUI_WIN_NO_MOVE = 1 << 2,
    EF_GUI_WIN_NO_SCROLLBAR = 1 << 3,
    EF_GUI_WIN_NO_COLLAPSE = 1 << 5,
    EF_GUI_WIN_NO_BACKGROUND = 1 << 7,
    EF_GUI_WIN_NO_INPUTS = (1 << 9) | (1 << 18) | (1 << 19),
    EF_GUI_WIN_NO_BRING_TO_FRONT = 1 << 13,
    EF_GUI_WIN_FIXED = 1 | 2 | 4 | 32 | (1 << 8) /* no title bar, fixed, no saved settings */,
    /* a fixed panel without its own background fill (the clear colour shows through) */
    EF_GUI_WIN_PANEL = 1 | 2 | 4 | 32 | (1 << 8) | (1 << 7),
};

/* Opens the window (GL 3.3 core context, ImGui with the dark style, font scaled by
 * font_scale). Installs key/char/close callbacks before ImGui's so that ImGui chains to them.
 * Returns 0 or EF_ERR_INTERNAL (no display, no GL). One window per process. */
int ef_gui_open(const char *title, int width, int height, float font_scale);
/* Closes the window and shuts ImGui and GLFW down. Safe to call when not open. */
void ef_gui_close(void);

/* Polls events and starts an ImGui frame. */
void ef_gui_begin_frame(void);
/* Renders the frame; if read_back is non-NULL, also reads the rendered frame buffer (RGB,
 * top row first) into a malloc'ed buffer *read_back (*rw x *rh x 3; caller frees). Then swaps. */
int ef_gui_end_frame(uint8_t **read_back, int *rw, int *rh);
/* 1 once the user asked to close the window (title-bar X, Alt+F4); the window stays open
 * until the caller decides (ef_gui_clear_close_request cancels the request). */
int ef_gui_close_requested(void);
void ef_gui_clear_close_request(void);
/* Window (logical) size in pixels. */
void ef_gui_window_size(int *w, int *h);
/* Seconds since ef_gui_open (glfwGetTime). */
double ef_gui_time(void);
/* Sets the window title. */
void ef_gui_set_title(const char *title);

/* ---- input (this frame) ---- */
/* How many times key went down this frame (0 if not; repeat: auto-repeats count too). Ignores
 * keys other than F1..F25 while a text field has the keyboard. */
int ef_gui_key_pressed(int key, int repeat);
int ef_gui_key_down(int key);
/* EF_GUI_MOD_* bits held now. */
int ef_gui_mods(void);
/* 1 if the character c (Unicode code point, e.g. '?') was typed this frame. */
int ef_gui_char_typed(unsigned c);
/* 1 if a text field is being edited (then single-key shortcuts should be ignored). */
int ef_gui_want_text_input(void);
void ef_gui_mouse_pos(float *x, float *y);
int ef_gui_mouse_down(int button);
int ef_gui_mouse_clicked(int button);
float ef_gui_mouse_wheel(void);
void ef_gui_mouse_delta(float *dx, float *dy);

/* ---- windows and layout ---- */
/* Begins a window placed at (x, y) with size (w, h) every frame. Returns 1 if visible; call
 * ef_gui_end_window in every case. */
int ef_gui_begin_window(const char *name, float x, float y, float w, float h, int flags);
void ef_gui_end_window(void);
/* Background opacity of the next window. */
void ef_gui_set_next_window_bg_alpha(float a);
int ef_gui_begin_child(const char *id, float w, float h, int border);
void ef_gui_end_child(void);
void ef_gui_same_line(float spacing);
void ef_gui_separator(void);
void ef_gui_spacing(void);
void ef_gui_dummy(float w, float h);
void ef_gui_cursor_screen_pos(float *x, float *y);
void ef_gui_set_cursor_screen_pos(float x, float y);
void ef_gui_content_avail(float *w, float *h);
void ef_gui_push_id(int id);
void ef_gui_pop_id(void);
void ef_gui_push_item_width(float w);
void ef_gui_pop_item_width(void);
void ef_gui_set_font_scale(float s); /* SetWindowFontScale */

/* ---- widgets ---- */
void ef_gui_text(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
void ef_gui_text_colored(uint32_t col, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
void ef_gui_text_wrapped(const char *text);
void ef_gui_text_wrapped_colored(uint32_t col, const char *text);
int ef_gui_button(const char *label, float w, float h);
/* A button drawn in colour col (0 = default). */
int ef_gui_button_colored(const char *label, uint32_t col, float w, float h);
int ef_gui_checkbox(const char *label, int *v);
int ef_gui_slider_float(const char *label, float *v, float lo, float hi, const char *fmt);
int ef_gui_slider_int(const char *label, int *v, int lo, int hi, const char *fmt);
int ef_gui_input_text(const char *label, char *buf, int bufsz);
/* A text field showing hint (greyed) while empty. */
int ef_gui_input_text_hint(const char *label, const char *hint, char *buf, int bufsz);
/* Like ef_gui_input_text but returns 1 only when Enter is pressed in the field. */
int ef_gui_input_text_enter(const char *label, char *buf, int bufsz);
/* 1 if the last item lost the keyboard focus after being edited this frame. */
int ef_gui_item_deactivated_after_edit(void);
/* Gives the keyboard focus to the next widget. */
void ef_gui_set_keyboard_focus_here(void);
int ef_gui_input_int(const char *label, int *v);
int ef_gui_selectable(const char *label, int selected, int span_columns);
int ef_gui_combo(const char *label, int *current, const char *const *items, int n);
int ef_gui_radio(const char *label, int active);
void ef_gui_progress_bar(float fraction, float w, float h, const char *overlay);
void ef_gui_tooltip(const char *text);       /* tooltip for the last item when hovered */
int ef_gui_item_hovered(void);
int ef_gui_item_active(void);
/* An invisible button of size (w, h) at the cursor (for custom-drawn areas). */
int ef_gui_invisible_button(const char *id, float w, float h);
/* Tables (ImGui BeginTable with borders, row background, scroll-y when h > 0). */
int ef_gui_begin_table(const char *id, int columns, float w, float h);
void ef_gui_table_setup_column(const char *label, float width);
void ef_gui_table_headers_row(void);
void ef_gui_table_next_row(void);
int ef_gui_table_next_column(void);
void ef_gui_end_table(void);

/* ---- popups ---- */
void ef_gui_open_popup(const char *id);
/* A centred modal popup; returns 1 while open (then call ef_gui_end_popup). */
int ef_gui_begin_modal(const char *id);
void ef_gui_end_popup(void);
void ef_gui_close_current_popup(void);
int ef_gui_popup_open(const char *id);

/* ---- textures (RGB or gray 8-bit, rows top first) ---- */
/* Creates or updates (*tex != 0: same size required, else recreated) an RGB/gray texture. */
int ef_gui_texture_upload(unsigned *tex, int w, int h, int channels, const uint8_t *pixels);
void ef_gui_texture_free(unsigned tex);
/* Draws tex at the cursor with size (w, h), showing the uv rectangle (u0,v0)-(u1,v1). */
void ef_gui_image(unsigned tex, float w, float h, float u0, float v0, float u1, float v1);

/* ---- drawing on the current window (screen coordinates) ---- */
void ef_gui_draw_line(float x0, float y0, float x1, float y1, uint32_t col, float thick);
void ef_gui_draw_polyline(const float *xy, int n, uint32_t col, float thick);
void ef_gui_draw_circle(float x, float y, float r, uint32_t col, float thick);
void ef_gui_draw_circle_filled(float x, float y, float r, uint32_t col);
void ef_gui_draw_rect(float x0, float y0, float x1, float y1, uint32_t col, float thick);
void ef_gui_draw_rect_filled(float x0, float y0, float x1, float y1, uint32_t col);
void ef_gui_draw_text(float x, float y, uint32_t col, const char *text);
/* Text drawn in a larger font size (pixels). */
void ef_gui_draw_text_sized(float x, float y, float size, uint32_t col, const char *text);
void ef_gui_calc_text_size(const char *text, float *w, float *h);
/* Draws an image tex into the rectangle (x0,y0)-(x1,y1) with uv (u0,v0)-(u1,v1). */
void ef_gui_draw_image(unsigned tex, float x0, float y0, float x1, float y1, float u0, float v0, float u1, float v1);
void ef_gui_push_clip(float x0, float y0, float x1, float y1);
void ef_gui_pop_clip(void);
/* Draws on top of every window (foreground draw list) — for overlays. */
void ef_gui_draw_foreground_rect_filled(float x0, float y0, float x1, float y1, uint32_t col);
void ef_gui_draw_foreground_text_sized(float x, float y, float size, uint32_t col, const char *text);

#ifdef __cplusplus
}
#endif
#endif
