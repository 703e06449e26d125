/* emofap annotator: the zoomable view of the displayed frame (see shell_internal.h). */
#include <math.h>

#include "adapters/gui.h"
#include "annotator/shell_internal.h"

void ef_frameview_reset(EfFrameView *v)
{
    v->zoom = 1;
    v->pan_x = v->pan_y = 0.5f;
}

void ef_frameview_draw(EfShell *sh, EfFrameView *v, const char *id, float x, float y, float w, float h, int pan)
{
    ef_gui_set_cursor_screen_pos(x, y);
    ef_gui_invisible_button(id, w, h);
    v->hovered = ef_gui_item_hovered();
    v->active = ef_gui_item_active();
    v->scale = 0;
    if (!(sh->tex && sh->tex_w > 0)) {
        ef_gui_draw_text(x + 10, y + 10, EF_COL_TEXT_DIM, "decoding...");
        return;
    }
    float iw = (float)sh->tex_w, ih = (float)sh->tex_h;
    float s = fminf(w / iw, h / ih);
    float dw = iw * s, dh = ih * s, dx = x + (w - dw) / 2, dy = y + (h - dh) / 2;
    float mx, my;
    ef_gui_mouse_pos(&mx, &my);
    if (v->hovered) {
        float wheel = ef_gui_mouse_wheel();
        if (wheel != 0) {
            float z0 = v->zoom, z1 = z0 * powf(1.2f, wheel);
            if (z1 < 1) z1 = 1;
            if (z1 > 16) z1 = 16;
            float fu = (mx - dx) / dw, fv = (my - dy) / dh;
            float u = v->pan_x - 0.5f / z0 + fu / z0, vv = v->pan_y - 0.5f / z0 + fv / z0;
            v->pan_x = u - fu / z1 + 0.5f / z1;
            v->pan_y = vv - fv / z1 + 0.5f / z1;
            v->zoom = z1;
        }
    }
    if (v->active && pan) {
        float ddx, ddy;
        ef_gui_mouse_delta(&ddx, &ddy);
        v->pan_x -= ddx / dw / v->zoom;
        v->pan_y -= ddy / dh / v->zoom;
    }
    float half = 0.5f / v->zoom;
    if (v->pan_x < half) v->pan_x = half;
    if (v->pan_x > 1 - half) v->pan_x = 1 - half;
    if (v->pan_y < half) v->pan_y = half;
    if (v->pan_y > 1 - half) v->pan_y = 1 - half;
    ef_gui_draw_image(sh->tex, dx, dy, dx + dw, dy + dh, v->pan_x - half, v->pan_y - half, v->pan_x + half, v->pan_y + half);
    /* image pixel p -> screen: dx + (p / iw - (pan_x - half)) * zoom * dw */
    v->scale = v->zoom * s;
    v->ox = dx - (v->pan_x - half) * v->zoom * dw;
    v->oy = dy - (v->pan_y - half) * v->zoom * dh;
    v->x0 = dx;
    v->y0 = dy;
    v->x1 = dx + dw;
    v->y1 = dy + dh;
}
