#include "mrs_vlaw.h"

#include "mrs_internal.h"

void mrs_vlaw_params_default_f32(mrs_vlaw_params_f32 *p)
{
    if (p == NULL) {
        return;
    }
    p->g = MRS_VLAW_DEFAULT_G;
    p->b = MRS_VLAW_DEFAULT_B;
    p->vmin = MRS_VLAW_DEFAULT_VMIN;
    p->vmax = MRS_VLAW_DEFAULT_VMAX;
}

mrs_status_t mrs_vlaw_validate_f32(const mrs_vlaw_params_f32 *p)
{
    if (p == NULL) {
        return MRS_ERR_NULL;
    }
    if (!mrs_finite(p->g) || !(p->g > 0.0f)) {
        return MRS_ERR_VLAW_G;
    }
    if (!mrs_finite(p->b) || !(p->b > 0.0f)) {
        return MRS_ERR_VLAW_B;
    }
    if (!mrs_finite(p->vmin) || p->vmin < 0.0f) {
        return MRS_ERR_VLAW_VMIN;
    }
    if (!mrs_finite(p->vmax) || !(p->vmax > p->vmin) || p->vmax > MRS_COIL_VOLTAGE_RATING) {
        return MRS_ERR_VLAW_VMAX;
    }
    return MRS_OK;
}

float mrs_clip_f32(float x, float lo, float hi)
{
    /* Written so that NaN fails the first test and lands on lo. */
    if (!(x > lo)) {
        return lo;
    }
    if (x > hi) {
        return hi;
    }
    return x;
}

float mrs_vlaw_demand_f32(const mrs_vlaw_params_f32 *p, float fc, float fd)
{
    return p->g * (fc - p->b * fd) * mrs_sign(fd);
}

float mrs_vlaw_voltage_f32(const mrs_vlaw_params_f32 *p, float fc, float fd)
{
    return mrs_clip_f32(mrs_vlaw_demand_f32(p, fc, fd), p->vmin, p->vmax);
}
