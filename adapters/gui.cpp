// emofap adapters: GLFW + OpenGL 3 + Dear ImGui 1.86 behind the C interface of gui.h.
// Debian's backend headers use fixed-width types without including <cstdint>: include it first.
#include <cstdint>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#define GL_SILENCE_DEPRECATION
#include <GLFW/glfw3.h>
#include <GL/gl.h>

#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include "adapters/gui.h"
#include "core/error.h"

namespace {

struct GuiState {
    GLFWwindow *window = nullptr;
    int close_requested = 0;
    unsigned chars[64];
    int n_chars = 0;
    // Key presses of this frame, recorded by our own callback: ImGui 1.86 samples io.KeysDown
    // once per frame and misses a press and release that arrive in the same poll (xdotool).
    int keys[64];
    int key_mods[64];
    int n_keys = 0;
};
GuiState g;

void on_close(GLFWwindow *w)
{
    g.close_requested = 1;
    glfwSetWindowShouldClose(w, GLFW_FALSE);
}

void on_char(GLFWwindow *, unsigned int c)
{
    if (g.n_chars < 64) g.chars[g.n_chars++] = c;
}

void on_key(GLFWwindow *, int key, int, int action, int mods)
{
    if ((action == GLFW_PRESS || action == GLFW_REPEAT) && g.n_keys < 64) {
        g.keys[g.n_keys] = action == GLFW_REPEAT ? -key : key;
        g.key_mods[g.n_keys++] = mods;
    }
}

void on_glfw_error(int code, const char *desc)
{
    ef_error_set(EF_ERR_INTERNAL, "GLFW error %d: %s", code, desc);
}

inline ImU32 col32(uint32_t c) { return (ImU32)c; }

}  // namespace

extern "C" {

int ef_gui_open(const char *title, int width, int height, float font_scale)
{
    try {
        if (g.window) return ef_error_set(EF_ERR_INTERNAL, "the GUI window is already open");
        glfwSetErrorCallback(on_glfw_error);
        if (!glfwInit()) {
            if (!ef_error_code()) ef_error_set(EF_ERR_INTERNAL, "cannot initialise GLFW (is DISPLAY set?)");
            return EF_ERR_INTERNAL;
        }
        glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 0);
        // Never larger than the screen's work area (a 1280x800 window on a 1024x768 screen
        // would show only part of the layout): the application lays out to the actual size.
        if (GLFWmonitor *mon = glfwGetPrimaryMonitor()) {
            int mx = 0, my = 0, mw = 0, mh = 0;
            glfwGetMonitorWorkarea(mon, &mx, &my, &mw, &mh);
            if (mw >= 320 && width > mw) width = mw;
            if (mh >= 240 && height > mh) height = mh;
        }
        g.window = glfwCreateWindow(width, height, title, nullptr, nullptr);
        if (!g.window) {
            glfwTerminate();
            return ef_error_set(EF_ERR_INTERNAL, "cannot create a %dx%d OpenGL 3 window (is DISPLAY set?)", width, height);
        }
        glfwMakeContextCurrent(g.window);
        glfwSwapInterval(0);  // the application paces its own frames
        // Our callbacks first: ImGui's backend chains to previously installed callbacks.
        glfwSetWindowCloseCallback(g.window, on_close);
        glfwSetCharCallback(g.window, on_char);
        glfwSetKeyCallback(g.window, on_key);
        IMGUI_CHECKVERSION();
        ImGui::CreateContext();
        ImGuiIO &io = ImGui::GetIO();
        io.IniFilename = nullptr;  // layout is fixed by the application
        io.FontGlobalScale = font_scale > 0 ? font_scale : 1.0f;
        ImGui::StyleColorsDark();
        ImGuiStyle &st = ImGui::GetStyle();
        st.WindowRounding = 0.0f;
        st.Colors[ImGuiCol_WindowBg].w = 1.0f;  // opaque: popups and help are readable
        st.FrameRounding = 3.0f;
        if (!ImGui_ImplGlfw_InitForOpenGL(g.window, true) || !ImGui_ImplOpenGL3_Init("#version 130")) {
            ef_gui_close();
            return ef_error_set(EF_ERR_INTERNAL, "cannot initialise the ImGui GLFW/OpenGL3 backends");
        }
        g.close_requested = 0;
        return 0;
    } catch (...) {
        return ef_error_set(EF_ERR_INTERNAL, "GUI: exception while opening the window");
    }
}

void ef_gui_close(void)
{
    try {
        if (ImGui::GetCurrentContext()) {
            if (g.window) {
                ImGui_ImplOpenGL3_Shutdown();
                ImGui_ImplGlfw_Shutdown();
            }
            ImGui::DestroyContext();
        }
        if (g.window) {
            glfwDestroyWindow(g.window);
            g.window = nullptr;
            glfwTerminate();
        }
    } catch (...) {
    }
}

void ef_gui_begin_frame(void)
{
    try {
        g.n_chars = 0;
        g.n_keys = 0;
        glfwPollEvents();
        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ImGui::NewFrame();
    } catch (...) {
    }
}

int ef_gui_end_frame(uint8_t **read_back, int *rw, int *rh)
{
    try {
        ImGui::Render();
        int w = 0, h = 0;
        glfwGetFramebufferSize(g.window, &w, &h);
        glViewport(0, 0, w, h);
        // The clear colour is the window background: panels drawn with EF_GUI_WIN_NO_BACKGROUND
        // cost no fill (software GL is fill-rate bound).
        ImVec4 bg = ImGui::GetStyle().Colors[ImGuiCol_WindowBg];
        glClearColor(bg.x, bg.y, bg.z, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
        int rc = 0;
        if (read_back) {
            *read_back = nullptr;
            uint8_t *buf = (uint8_t *)malloc((size_t)w * h * 3);
            uint8_t *row = (uint8_t *)malloc((size_t)w * 3);
            if (!buf || !row) {
                free(buf);
                free(row);
                rc = ef_error_set(EF_ERR_NOMEM, "GUI: no memory for a %dx%d screenshot", w, h);
            } else {
                glPixelStorei(GL_PACK_ALIGNMENT, 1);
                glReadBuffer(GL_BACK);
                glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, buf);
                for (int y = 0; y < h / 2; y++) {  // GL rows are bottom first
                    uint8_t *a = buf + (size_t)y * w * 3, *b = buf + (size_t)(h - 1 - y) * w * 3;
                    memcpy(row, a, (size_t)w * 3);
                    memcpy(a, b, (size_t)w * 3);
                    memcpy(b, row, (size_t)w * 3);
                }
                free(row);
                *read_back = buf;
                *rw = w;
                *rh = h;
            }
        }
        glfwSwapBuffers(g.window);
        return rc;
    } catch (...) {
        return ef_error_set(EF_ERR_INTERNAL, "GUI: exception while rendering");
    }
}

int ef_gui_close_requested(void) { return g.close_requested; }
void ef_gui_clear_close_request(void) { g.close_requested = 0; }

void ef_gui_window_size(int *w, int *h)
{
    if (g.window) glfwGetWindowSize(g.window, w, h);
    else *w = *h = 0;
}

double ef_gui_time(void) { return glfwGetTime(); }

void ef_gui_set_title(const char *title)
{
    if (g.window) glfwSetWindowTitle(g.window, title);
}

/* ---- input ---- */
int ef_gui_key_pressed(int key, int repeat)
{
    // function keys type no text: they work while a text field is being edited
    if (ImGui::GetIO().WantTextInput && !(key >= GLFW_KEY_F1 && key <= GLFW_KEY_F25)) return 0;
    int n = 0;
    for (int i = 0; i < g.n_keys; i++)
        if (g.keys[i] == key || (repeat && g.keys[i] == -key)) n++;
    return n;
}
int ef_gui_key_down(int key)
{
    if (ImGui::GetIO().WantTextInput) return 0;
    return ImGui::IsKeyDown(key) ? 1 : 0;
}
int ef_gui_mods(void)
{
    ImGuiIO &io = ImGui::GetIO();
    int m = (io.KeyShift ? EF_GUI_MOD_SHIFT : 0) | (io.KeyCtrl ? EF_GUI_MOD_CTRL : 0) | (io.KeyAlt ? EF_GUI_MOD_ALT : 0);
    for (int i = 0; i < g.n_keys; i++) {  // modifiers held with this frame's key presses
        if (g.key_mods[i] & GLFW_MOD_SHIFT) m |= EF_GUI_MOD_SHIFT;
        if (g.key_mods[i] & GLFW_MOD_CONTROL) m |= EF_GUI_MOD_CTRL;
        if (g.key_mods[i] & GLFW_MOD_ALT) m |= EF_GUI_MOD_ALT;
    }
    return m;
}
int ef_gui_char_typed(unsigned c)
{
    if (ImGui::GetIO().WantTextInput) return 0;
    for (int i = 0; i < g.n_chars; i++)
        if (g.chars[i] == c) return 1;
    return 0;
}
int ef_gui_want_text_input(void) { return ImGui::GetIO().WantTextInput ? 1 : 0; }
void ef_gui_mouse_pos(float *x, float *y)
{
    ImVec2 p = ImGui::GetMousePos();
    *x = p.x;
    *y = p.y;
}
int ef_gui_mouse_down(int button) { return ImGui::IsMouseDown(button) ? 1 : 0; }
int ef_gui_mouse_clicked(int button) { return ImGui::IsMouseClicked(button) ? 1 : 0; }
float ef_gui_mouse_wheel(void) { return ImGui::GetIO().MouseWheel; }
void ef_gui_mouse_delta(float *dx, float *dy)
{
    ImVec2 d = ImGui::GetIO().MouseDelta;
    *dx = d.x;
    *dy = d.y;
}

/* ---- windows and layout ---- */
int ef_gui_begin_window(const char *name, float x, float y, float w, float h, int flags)
{
    ImGui::SetNextWindowPos(ImVec2(x, y), ImGuiCond_Always);
    ImGui::SetNextWindowSize(ImVec2(w, h), ImGuiCond_Always);
    return ImGui::Begin(name, nullptr, flags) ? 1 : 0;
}
void ef_gui_end_window(void) { ImGui::End(); }
void ef_gui_set_next_window_bg_alpha(float a) { ImGui::SetNextWindowBgAlpha(a); }
int ef_gui_begin_child(const char *id, float w, float h, int border)
{
    return ImGui::BeginChild(id, ImVec2(w, h), border != 0) ? 1 : 0;
}
void ef_gui_end_child(void) { ImGui::EndChild(); }
void ef_gui_same_line(float spacing) { ImGui::SameLine(0.0f, spacing); }
void ef_gui_separator(void) { ImGui::Separator(); }
void ef_gui_spacing(void) { ImGui::Spacing(); }
void ef_gui_dummy(float w, float h) { ImGui::Dummy(ImVec2(w, h)); }
void ef_gui_cursor_screen_pos(float *x, float *y)
{
    ImVec2 p = ImGui::GetCursorScreenPos();
    *x = p.x;
    *y = p.y;
}
void ef_gui_set_cursor_screen_pos(float x, float y) { ImGui::SetCursorScreenPos(ImVec2(x, y)); }
void ef_gui_content_avail(float *w, float *h)
{
    ImVec2 a = ImGui::GetContentRegionAvail();
    *w = a.x;
    *h = a.y;
}
void ef_gui_push_id(int id) { ImGui::PushID(id); }
void ef_gui_pop_id(void) { ImGui::PopID(); }
void ef_gui_push_item_width(float w) { ImGui::PushItemWidth(w); }
void ef_gui_pop_item_width(void) { ImGui::PopItemWidth(); }
void ef_gui_set_font_scale(float s) { ImGui::SetWindowFontScale(s); }

/* ---- widgets ---- */
void ef_gui_text(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    ImGui::TextV(fmt, ap);
    va_end(ap);
}
void ef_gui_text_colored(uint32_t col, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    ImGui::TextColoredV(ImGui::ColorConvertU32ToFloat4(col32(col)), fmt, ap);
    va_end(ap);
}
void ef_gui_text_wrapped(const char *text) { ImGui::TextWrapped("%s", text); }
void ef_gui_text_wrapped_colored(uint32_t col, const char *text)
{
    ImGui::PushStyleColor(ImGuiCol_Text, ImGui::ColorConvertU32ToFloat4(col32(col)));
    ImGui::TextWrapped("%s", text);
    ImGui::PopStyleColor();
}
int ef_gui_button(const char *label, float w, float h) { return ImGui::Button(label, ImVec2(w, h)) ? 1 : 0; }
int ef_gui_button_colored(const char *label, uint32_t col, float w, float h)
{
    if (!col) return ef_gui_button(label, w, h);
    ImVec4 c = ImGui::ColorConvertU32ToFloat4(col32(col));
    ImGui::PushStyleColor(ImGuiCol_Button, c);
    ImGui::PushStyleColor(ImGuiCol_ButtonHovered, ImVec4(c.x * 1.2f, c.y * 1.2f, c.z * 1.2f, c.w));
    bool r = ImGui::Button(label, ImVec2(w, h));
    ImGui::PopStyleColor(2);
    return r ? 1 : 0;
}
int ef_gui_checkbox(const char *label, int *v)
{
    bool b = *v != 0;
    bool r = ImGui::Checkbox(label, &b);
    *v = b ? 1 : 0;
    return r ? 1 : 0;
}
int ef_gui_slider_float(const char *label, float *v, float lo, float hi, const char *fmt)
{
    return ImGui::SliderFloat(label, v, lo, hi, fmt ? fmt : "%.2f") ? 1 : 0;
}
int ef_gui_slider_int(const char *label, int *v, int lo, int hi, const char *fmt)
{
    return ImGui::SliderInt(label, v, lo, hi, fmt ? fmt : "%d") ? 1 : 0;
}
int ef_gui_input_text(const char *label, char *buf, int bufsz)
{
    return ImGui::InputText(label, buf, (size_t)bufsz) ? 1 : 0;
}
int ef_gui_input_text_hint(const char *label, const char *hint, char *buf, int bufsz)
{
    return ImGui::InputTextWithHint(label, hint, buf, (size_t)bufsz) ? 1 : 0;
}
int ef_gui_input_text_enter(const char *label, char *buf, int bufsz)
{
    return ImGui::InputText(label, buf, (size_t)bufsz, ImGuiInputTextFlags_EnterReturnsTrue) ? 1 : 0;
}
int ef_gui_item_deactivated_after_edit(void) { return ImGui::IsItemDeactivatedAfterEdit() ? 1 : 0; }
void ef_gui_set_keyboard_focus_here(void) { ImGui::SetKeyboardFocusHere(); }
int ef_gui_input_int(const char *label, int *v) { return ImGui::InputInt(label, v) ? 1 : 0; }
int ef_gui_selectable(const char *label, int selected, int span_columns)
{
    return ImGui::Selectable(label, selected != 0, span_columns ? ImGuiSelectableFlags_SpanAllColumns : 0) ? 1 : 0;
}
int ef_gui_combo(const char *label, int *current, const char *const *items, int n)
{
    try {
        std::vector<const char *> v(items, items + n);
        return ImGui::Combo(label, current, v.data(), n) ? 1 : 0;
    } catch (...) {
        return 0;
    }
}
int ef_gui_radio(const char *label, int active) { return ImGui::RadioButton(label, active != 0) ? 1 : 0; }
void ef_gui_progress_bar(float fraction, float w, float h, const char *overlay)
{
    ImGui::ProgressBar(fraction, ImVec2(w, h), overlay);
}
void ef_gui_tooltip(const char *text)
{
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", text);
}
int ef_gui_item_hovered(void) { return ImGui::IsItemHovered() ? 1 : 0; }
int ef_gui_item_active(void) { return ImGui::IsItemActive() ? 1 : 0; }
int ef_gui_invisible_button(const char *id, float w, float h)
{
    if (w < 1) w = 1;
    if (h < 1) h = 1;
    return ImGui::InvisibleButton(id, ImVec2(w, h)) ? 1 : 0;
}
int ef_gui_begin_table(const char *id, int columns, float w, float h)
{
    ImGuiTableFlags f = ImGuiTableFlags_Borders | ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingStretchProp;
    if (h > 0) f |= ImGuiTableFlags_ScrollY;
    return ImGui::BeginTable(id, columns, f, ImVec2(w, h)) ? 1 : 0;
}
void ef_gui_table_setup_column(const char *label, float width)
{
    ImGui::TableSetupColumn(label, width > 0 ? ImGuiTableColumnFlags_WidthFixed : ImGuiTableColumnFlags_WidthStretch, width);
}
void ef_gui_table_headers_row(void)
{
    ImGui::TableSetupScrollFreeze(0, 1);
    ImGui::TableHeadersRow();
}
void ef_gui_table_next_row(void) { ImGui::TableNextRow(); }
int ef_gui_table_next_column(void) { return ImGui::TableNextColumn() ? 1 : 0; }
void ef_gui_end_table(void) { ImGui::EndTable(); }

/* ---- popups ---- */
void ef_gui_open_popup(const char *id) { ImGui::OpenPopup(id); }
int ef_gui_begin_modal(const char *id)
{
    ImGuiIO &io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x * 0.5f, io.DisplaySize.y * 0.5f), ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    return ImGui::BeginPopupModal(id, nullptr, ImGuiWindowFlags_AlwaysAutoResize) ? 1 : 0;
}
void ef_gui_end_popup(void) { ImGui::EndPopup(); }
void ef_gui_close_current_popup(void) { ImGui::CloseCurrentPopup(); }
int ef_gui_popup_open(const char *id) { return ImGui::IsPopupOpen(id) ? 1 : 0; }

/* ---- textures ---- */
int ef_gui_texture_upload(unsigned *tex, int w, int h, int channels, const uint8_t *pixels)
{
    try {
        if (w <= 0 || h <= 0 || (channels != 1 && channels != 3))
            return ef_error_set(EF_ERR_RANGE, "GUI: cannot upload a %dx%dx%d texture", w, h, channels);
        std::vector<uint8_t> rgb;
        const uint8_t *src = pixels;
        if (channels == 1) {  // core-profile-safe: expand gray to RGB
            rgb.resize((size_t)w * h * 3);
            for (size_t i = 0; i < (size_t)w * h; i++) rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = pixels[i];
            src = rgb.data();
        }
        GLuint t = *tex;
        GLint pw = 0, ph = 0;
        if (t) {
            glBindTexture(GL_TEXTURE_2D, t);
            glGetTexLevelParameteriv(GL_TEXTURE_2D, 0, GL_TEXTURE_WIDTH, &pw);
            glGetTexLevelParameteriv(GL_TEXTURE_2D, 0, GL_TEXTURE_HEIGHT, &ph);
        } else {
            glGenTextures(1, &t);
            glBindTexture(GL_TEXTURE_2D, t);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        }
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
        if (pw == w && ph == h)
            glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, src);
        else
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB, w, h, 0, GL_RGB, GL_UNSIGNED_BYTE, src);
        *tex = t;
        return 0;
    } catch (...) {
        return ef_error_set(EF_ERR_NOMEM, "GUI: exception while uploading a texture");
    }
}
void ef_gui_texture_free(unsigned tex)
{
    GLuint t = tex;
    if (t) glDeleteTextures(1, &t);
}
void ef_gui_image(unsigned tex, float w, float h, float u0, float v0, float u1, float v1)
{
    ImGui::Image((ImTextureID)(intptr_t)tex, ImVec2(w, h), ImVec2(u0, v0), ImVec2(u1, v1));
}

/* ---- drawing ---- */
void ef_gui_draw_line(float x0, float y0, float x1, float y1, uint32_t col, float thick)
{
    ImGui::GetWindowDrawList()->AddLine(ImVec2(x0, y0), ImVec2(x1, y1), col32(col), thick);
}
void ef_gui_draw_polyline(const float *xy, int n, uint32_t col, float thick)
{
    if (n < 2) return;
    try {
        std::vector<ImVec2> p((size_t)n);
        for (int i = 0; i < n; i++) p[(size_t)i] = ImVec2(xy[2 * i], xy[2 * i + 1]);
        ImGui::GetWindowDrawList()->AddPolyline(p.data(), n, col32(col), 0, thick);
    } catch (...) {
    }
}
void ef_gui_draw_circle(float x, float y, float r, uint32_t col, float thick)
{
    ImGui::GetWindowDrawList()->AddCircle(ImVec2(x, y), r, col32(col), 0, thick);
}
void ef_gui_draw_circle_filled(float x, float y, float r, uint32_t col)
{
    ImGui::GetWindowDrawList()->AddCircleFilled(ImVec2(x, y), r, col32(col), 0);
}
void ef_gui_draw_rect(float x0, float y0, float x1, float y1, uint32_t col, float thick)
{
    ImGui::GetWindowDrawList()->AddRect(ImVec2(x0, y0), ImVec2(x1, y1), col32(col), 0.0f, 0, thick);
}
void ef_gui_draw_rect_filled(float x0, float y0, float x1, float y1, uint32_t col)
{
    ImGui::GetWindowDrawList()->AddRectFilled(ImVec2(x0, y0), ImVec2(x1, y1), col32(col));
}
void ef_gui_draw_text(float x, float y, uint32_t col, const char *text)
{
    ImGui::GetWindowDrawList()->AddText(ImVec2(x, y), col32(col), text);
}
void ef_gui_draw_text_sized(float x, float y, float size, uint32_t col, const char *text)
{
    ImGui::GetWindowDrawList()->AddText(ImGui::GetFont(), size, ImVec2(x, y), col32(col), text);
}
void ef_gui_calc_text_size(const char *text, float *w, float *h)
{
    ImVec2 s = ImGui::CalcTextSize(text);
    *w = s.x;
    *h = s.y;
}
void ef_gui_draw_image(unsigned tex, float x0, float y0, float x1, float y1, float u0, float v0, float u1, float v1)
{
    ImGui::GetWindowDrawList()->AddImage((ImTextureID)(intptr_t)tex, ImVec2(x0, y0), ImVec2(x1, y1), ImVec2(u0, v0), ImVec2(u1, v1));
}
void ef_gui_push_clip(float x0, float y0, float x1, float y1)
{
    ImGui::GetWindowDrawList()->PushClipRect(ImVec2(x0, y0), ImVec2(x1, y1), true);
}
void ef_gui_pop_clip(void) { ImGui::GetWindowDrawList()->PopClipRect(); }
void ef_gui_draw_foreground_rect_filled(float x0, float y0, float x1, float y1, uint32_t col)
{
    ImGui::GetForegroundDrawList()->AddRectFilled(ImVec2(x0, y0), ImVec2(x1, y1), col32(col));
}
void ef_gui_draw_foreground_text_sized(float x, float y, float size, uint32_t col, const char *text)
{
    ImGui::GetForegroundDrawList()->AddText(ImGui::GetFont(), size, ImVec2(x, y), col32(col), text);
}

}  // extern "C"
