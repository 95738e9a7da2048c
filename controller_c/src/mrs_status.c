#include "mrs_types.h"

#include <stddef.h>

static const char *const status_names[MRS_ERR__COUNT] = {
    [MRS_OK] = "MRS_OK",
    [MRS_ERR_NULL] = "MRS_ERR_NULL",
    [MRS_ERR_DT] = "MRS_ERR_DT",
    [MRS_ERR_DAMPER_MODEL] = "MRS_ERR_DAMPER_MODEL",
    [MRS_ERR_DAMPER_CB] = "MRS_ERR_DAMPER_CB",
    [MRS_ERR_DAMPER_F0] = "MRS_ERR_DAMPER_F0",
    [MRS_ERR_DAMPER_FY] = "MRS_ERR_DAMPER_FY",
    [MRS_ERR_DAMPER_K] = "MRS_ERR_DAMPER_K",
    [MRS_ERR_DAMPER_XD0] = "MRS_ERR_DAMPER_XD0",
    [MRS_ERR_DAMPER_GV] = "MRS_ERR_DAMPER_GV",
    [MRS_ERR_SMC_C0] = "MRS_ERR_SMC_C0",
    [MRS_ERR_SMC_DELTA] = "MRS_ERR_SMC_DELTA",
    [MRS_ERR_SMC_LAMBDA] = "MRS_ERR_SMC_LAMBDA",
    [MRS_ERR_SMC_SDOT_FILTER] = "MRS_ERR_SMC_SDOT_FILTER",
    [MRS_ERR_VLAW_G] = "MRS_ERR_VLAW_G",
    [MRS_ERR_VLAW_B] = "MRS_ERR_VLAW_B",
    [MRS_ERR_VLAW_VMIN] = "MRS_ERR_VLAW_VMIN",
    [MRS_ERR_VLAW_VMAX] = "MRS_ERR_VLAW_VMAX",
    [MRS_ERR_EST_HP] = "MRS_ERR_EST_HP",
    [MRS_ERR_EST_XDD_LP] = "MRS_ERR_EST_XDD_LP",
    [MRS_ERR_EST_BLEND] = "MRS_ERR_EST_BLEND",
    [MRS_ERR_EST_DEADBAND] = "MRS_ERR_EST_DEADBAND",
    [MRS_ERR_ECU_FAILSAFE_V] = "MRS_ERR_ECU_FAILSAFE_V",
};

const char *mrs_status_name(mrs_status_t status)
{
    const unsigned idx = (unsigned)status;
    if (idx >= (unsigned)MRS_ERR__COUNT || status_names[idx] == NULL) {
        return "MRS_ERR_UNKNOWN";
    }
    return status_names[idx];
}
