/*
 * rths/status.h -- return codes shared by every firmware module.
 *
 * A function that can fail returns rths_status.  RTHS_OK is 0; every failure has its
 * own code so a caller (and the host, which receives the code in an acknowledgement)
 * can tell exactly what went wrong.  rths_status_str() gives a constant message.
 * Modules that keep a context also keep the *first* error (first error wins) so a
 * later failure cannot hide the cause.
 *
 * Ranges: 1xx general, 2xx la, 3xx model, 4xx integrator, 5xx control, 6xx safety,
 * 7xx exec / state machine, 8xx hal / link.
 */
#ifndef RTHS_STATUS_H
#define RTHS_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__)
#define RTHS_MUST_CHECK __attribute__((warn_unused_result))
#else
#define RTHS_MUST_CHECK
#endif

#define RTHS_STATUS_LIST(X) \
  X(RTHS_OK,                       0, "ok") \
  X(RTHS_E_NULL,                 101, "null pointer argument") \
  X(RTHS_E_NONFINITE,            102, "NaN or Inf in input") \
  X(RTHS_E_CAPACITY,             103, "size exceeds compile-time capacity (limits.h)") \
  X(RTHS_E_RANGE,                104, "parameter outside its documented range") \
  X(RTHS_E_SIZE,                 105, "size is zero or inconsistent") \
  X(RTHS_E_LA_SINGULAR,          201, "matrix is singular") \
  X(RTHS_E_LA_NOT_SPD,           202, "matrix is not symmetric positive definite") \
  X(RTHS_E_LA_NOT_SYMMETRIC,     203, "matrix is not symmetric") \
  X(RTHS_E_LA_NO_CONVERGENCE,    204, "eigen solver did not converge") \
  X(RTHS_E_LA_PATTERN,           205, "sparse matrix pattern invalid (index out of range, unsorted, unsymmetric or outside the analyzed pattern)") \
  X(RTHS_E_MODEL_MASS,           301, "mass matrix is not symmetric positive definite") \
  X(RTHS_E_MODEL_STIFFNESS,      302, "stiffness matrix is not symmetric or has negative entries on its diagonal") \
  X(RTHS_E_MODEL_DAMPING,        303, "damping specification invalid (zeta < 0, mode index out of range or equal modes)") \
  X(RTHS_E_MODEL_ELEM_TYPE,      304, "unknown element type") \
  X(RTHS_E_MODEL_ELEM_DOF,       305, "element DOF out of range") \
  X(RTHS_E_MODEL_ELEM_PARAM,     306, "element parameter out of range") \
  X(RTHS_E_MODEL_CUREE_PARAM,    307, "CUREE parameter out of its valid range") \
  X(RTHS_E_MODEL_EXP_DOF,        308, "experimental DOF out of range") \
  X(RTHS_E_MODEL_LOAD,           309, "load pattern invalid") \
  X(RTHS_E_MODEL_ELEM_SOLVE,     310, "element state update did not converge") \
  X(RTHS_E_MAT_TYPE,             330, "unknown uniaxial material type") \
  X(RTHS_E_MAT_PARAM,            331, "uniaxial material parameter out of range") \
  X(RTHS_E_MAT_SOLVE,            332, "uniaxial material state update did not converge") \
  X(RTHS_E_SEC_FIBERS,           333, "fiber section has no fibers or more than RTHS_SEC_MAX_FIBERS") \
  X(RTHS_E_SEC_PARAM,            334, "fiber, patch or layer parameter invalid") \
  X(RTHS_E_SEC_MAT,              335, "fiber material index out of range") \
  X(RTHS_E_FE_ELEM_TYPE,         336, "unknown frame element type") \
  X(RTHS_E_FE_ELEM_TRANSF,       337, "unknown geometric transformation or beam integration") \
  X(RTHS_E_FE_ELEM_PARAM,        338, "frame element parameter out of range") \
  X(RTHS_E_FE_ELEM_GEOM,         339, "frame element geometry invalid (length)") \
  X(RTHS_E_FE_ELEM_MAT,          340, "frame element material or section reference invalid") \
  X(RTHS_E_FE_ELEM_SOLVE,        341, "frame element state determination failed (singular flexibility)") \
  X(RTHS_E_FE_NODE,              350, "FE model: node reference unknown, or node data invalid") \
  X(RTHS_E_FE_CONSTRAINT,        351, "FE model: constraint invalid (fixed, cyclic or conflicting DOF)") \
  X(RTHS_E_FE_MASS,              352, "FE model: nodal mass invalid") \
  X(RTHS_E_FE_DAMPING,           353, "FE model: damping invalid") \
  X(RTHS_E_FE_LOAD,              354, "FE model: time series, excitation or load pattern invalid") \
  X(RTHS_E_FE_RECORDER,          355, "FE model: recorder invalid") \
  X(RTHS_E_FE_ACTUATOR,          356, "FE model: actuator DOF combination invalid") \
  X(RTHS_E_FE_SINGULAR,          357, "FE model: the integration matrix is singular (unrestrained mechanism or massless DOF)") \
  X(RTHS_E_FE_SECTION,           358, "FE model: section definition invalid") \
  X(RTHS_E_INT_KIND,             401, "unknown integrator kind") \
  X(RTHS_E_INT_DT,               402, "integration time step must be finite and > 0") \
  X(RTHS_E_INT_RHO,              403, "rho_inf must be in [0, 1]") \
  X(RTHS_E_INT_NOT_PREPARED,     404, "integrator used before prepare") \
  X(RTHS_E_INT_SEQUENCE,         405, "integrator lifecycle call out of order") \
  X(RTHS_E_INT_SINGULAR,         406, "integration parameter matrix is singular") \
  X(RTHS_E_INT_DIVERGED,         407, "integrator state became non-finite") \
  X(RTHS_E_INT_PARAM,            408, "integrator parameter out of range") \
  X(RTHS_E_CTL_PARAM,            501, "controller/compensator parameter out of range") \
  X(RTHS_E_CTL_UNSTABLE,         502, "controller gain gives an unstable loop") \
  X(RTHS_E_CTL_KIND,             503, "unknown compensator or controller kind") \
  X(RTHS_E_CTL_LTI_AW,           504, "LTI anti-windup leaves the saturated dynamics unbounded (rho(A - L C) >= 1)") \
  X(RTHS_E_CTL_SETUP_GEOM,       505, "actuator setup geometry invalid (zero length, singular Jacobian)") \
  X(RTHS_E_CTL_SETUP_RANGE,      506, "setup displacement outside the kinematic range") \
  X(RTHS_E_SAFE_PARAM,           601, "safety limit invalid") \
  X(RTHS_E_SAFE_IND_PARAM,       602, "stability indicator parameter invalid") \
  X(RTHS_E_EXEC_STATE,           701, "command not allowed in the current run state") \
  X(RTHS_E_EXEC_CONFIG,          702, "configuration invalid") \
  X(RTHS_E_EXEC_NO_CONFIG,       703, "no configuration loaded") \
  X(RTHS_E_EXEC_INTERLOCK,       704, "refused: the E-stop / interlock input is tripped") \
  X(RTHS_E_HAL,                  801, "I/O backend failure") \
  X(RTHS_E_LINK_DECODE,          802, "message could not be decoded") \
  X(RTHS_E_LINK_CHECKSUM,        803, "checksum mismatch") \
  X(RTHS_E_LINK_AUTH,            804, "authentication failed") \
  X(RTHS_E_LINK_REPLAY,          805, "replayed or reordered message") \
  X(RTHS_E_LINK_SEQUENCE,        806, "chunk out of sequence") \
  X(RTHS_E_LINK_UNSUPPORTED,     807, "request not supported yet") \
  X(RTHS_E_LINK_STALE_BOOT,      808, "message signed for an earlier boot of the target")

typedef enum {
#define RTHS_X_ENUM(name, code, msg) name = code,
  RTHS_STATUS_LIST(RTHS_X_ENUM)
#undef RTHS_X_ENUM
} rths_status;

/* Constant message for a status code; "unknown status" for codes not in the list. */
const char *rths_status_str(rths_status s);

/* First-error-wins keeper.  Embed in a context; rths_err_set() records only the first. */
typedef struct {
  rths_status code;
  const char *msg;
} rths_err;

static inline rths_status rths_err_set(rths_err *e, rths_status s) {
  if (e && e->code == RTHS_OK && s != RTHS_OK) {
    e->code = s;
    e->msg = rths_status_str(s);
  }
  return s;
}

#ifdef __cplusplus
}
#endif
#endif /* RTHS_STATUS_H */
