/* FMI 2.0 Co-Simulation around the generated RK4 step: the C of footsim.fmu (built by footsim/embed/fmu.py).
 *
 * Compiled with generated/footsim_model.c and footsim_fmu.h, which footsim/embed/fmu.py writes from
 * generated/manifest.json and the preset: value references, names, start values, ranges. Every
 * variable lives in v[vr]; v[0 .. FMU_NP - 1] are the model's parameters, in the order of p.
 *
 * - A communication step is n >= 1 RK4 steps of the parameter dt; any other step size is fmi2Error.
 * - The Eq. 6 carry (theta2 values that warm-start the Newton iteration) is internal state, chained
 *   from step to step as in footsim/csrc/run.c.
 * - Inputs w, theta1 are held over a communication step, unless fmi2SetRealInputDerivatives gave
 *   their first derivatives (canInterpolateInputs): then each RK4 stage at time s sees
 *   u + du (s - t), t the communication point. Setting an input's value resets its derivative.
 * - The outputs are those of the step at the current time, state and inputs (direct feedthrough),
 *   evaluated when read.
 * - At the first step: H_ref = the ankle height at the foot angle theta1(t0) (a calculated
 *   parameter), v_impact = v0 where v_impact is 0, x0 = (0, 0, v0, v0), the carry seeded.
 * - The contact mode follows n_spheres (0: tangent point, else spheres) and the junction (patch or
 *   sharp), the step the rolling.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "footsim_fmu.h"
#include "steppers.h"

#define STEP_TOLERANCE 1e-6 /* of dt: how far a communication step or point may be off the dt grid */

typedef char ny_matches_the_step[(FMU_NY == FOOTSIM_STEP_TANGENT_NNZ_Y) ? 1 : -1];

/* The contact mode of run.c (steppers.h): tangent point with the patch junction, spheres, or the
 * tangent point with the sharp junction (0, 1, 3), plus 4 with the incremental rolling. */
static const stepper *stepper_for(double rolling, double n_spheres, double junction) {
  return stepper_of(4 * (int)rolling + (n_spheres > 0 ? 1 : (junction > 0.5 ? 3 : 0)));
}

typedef enum { INSTANTIATED, INITIALIZING, STEPPING, TERMINATED, FAILED } phase;

typedef struct {
  fmi2CallbackFunctions cb;
  char *name;
  phase phase;
  double v[FMU_NV];      /* every variable, by value reference */
  double du[2];          /* first derivatives of the inputs w, theta1 [1/s, rad/s] */
  double p[FMU_NP];      /* the model's p: H_ref and v_impact resolved */
  double x[NX], carry[NC_MAX], d[FOOTSIM_MODEL_ND_MAX];
  const stepper *st;
  double t0;             /* start time; the time is t0 + k dt */
  long k;                /* RK4 steps taken */
  int outputs_current;   /* v[FMU_Y ...] belong to the current state and inputs */
} model;

static void say(const model *m, fmi2Status status, const char *fmt, ...) {
  char msg[512];
  va_list ap;
  if (!m->cb.logger) return;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  m->cb.logger(m->cb.componentEnvironment, m->name, status,
               status == fmi2Warning ? "logStatusWarning" : "logStatusError", msg);
}

static fmi2Status fail(model *m, const char *fmt, const char *detail) {
  say(m, fmi2Error, fmt, detail);
  return fmi2Error;
}

static double now(const model *m) { return m->t0 + (double)m->k * m->v[FMU_DT]; }

static int out_of_range(int vr, double value) {
  const double lo = FMU_VAR[vr].lo, hi = FMU_VAR[vr].hi;
  const int open = FMU_VAR[vr].open;
  if (isnan(value) || (isinf(value) && hi != INFINITY)) return 1;
  return value < lo || value > hi || ((open & 1) && value == lo) || ((open & 2) && value == hi);
}

/* The ranges of the settable variables (footsim.model.params checks the sole and M_min < M_max as well). */
static fmi2Status check(model *m) {
  for (int vr = 0; vr < FMU_NV; ++vr) {
    if (FMU_VAR[vr].kind == FMU_CALCULATED || FMU_VAR[vr].kind == FMU_OUTPUT || !out_of_range(vr, m->v[vr])) continue;
    say(m, fmi2Error, "%s = %g is out of its range %s%g, %g%s", FMU_VAR[vr].name, m->v[vr],
        FMU_VAR[vr].open & 1 ? "(" : "[", FMU_VAR[vr].lo, FMU_VAR[vr].hi, FMU_VAR[vr].open & 2 ? ")" : "]");
    return fmi2Error;
  }
  if (m->v[FMU_N_SPHERES] != floor(m->v[FMU_N_SPHERES])) return fail(m, "%s must be a whole number", "n_spheres");
  return fmi2OK;
}

/* RK4 stage inputs (w, theta1 at s, s + dt/2, s + dt), s = offset from the communication point. */
static void stages_at(const model *m, double offset, double *stages) {
  const double dt = m->v[FMU_DT];
  for (int j = 0; j < 3; ++j) {
    const double s = offset + 0.5 * dt * j;
    stages[2 * j] = m->v[FMU_W] + m->du[0] * s;
    stages[2 * j + 1] = m->v[FMU_W + 1] + m->du[1] * s;
  }
}

/* The start of the stance, from the current parameters and inputs (again while no step was taken). */
static void begin(model *m) {
  double stages[6];
  const double v0 = m->v[FMU_V0], *dt = &m->v[FMU_DT];
  m->st = stepper_for(m->v[FMU_ROLLING], m->v[FMU_N_SPHERES], m->v[FMU_JUNCTION]);
  memcpy(m->p, m->v, sizeof m->p);
  if (m->p[FMU_V_IMPACT] == 0.0) m->p[FMU_V_IMPACT] = v0;
  m->v[FMU_H_REF] = set_ankle_height(m->st, m->v[FMU_W + 1], m->p, FMU_H_REF);
  m->x[0] = m->x[1] = 0.0;
  m->x[2] = m->x[3] = v0;
  memset(m->carry, 0, sizeof m->carry); /* Delta q2 of the incremental rolling starts at zero */
  stages_at(m, 0.0, stages);
  m->st->seed(m->x, m->p, stages, dt, m->carry);
  m->st->prepare(m->p, dt, m->d);
}

/* Check and begin while no step was taken; afterwards nothing to do. */
static fmi2Status ready(model *m) {
  fmi2Status status;
  if (m->k > 0) return fmi2OK;
  status = check(m);
  if (status == fmi2OK) begin(m);
  return status;
}

static fmi2Status update_outputs(model *m) {
  double stages[6], x_next[NX], carry_next[NC_MAX];
  fmi2Status status;
  if (m->outputs_current || m->phase == INSTANTIATED) return fmi2OK;
  if ((status = ready(m)) != fmi2OK) return status;
  stages_at(m, 0.0, stages);
  m->st->step(m->x, m->carry, stages, m->d, x_next, carry_next, &m->v[FMU_Y]);
  m->outputs_current = 1;
  return fmi2OK;
}

static model *as_model(fmi2Component c) { return (model *)c; }

static int valid_vr(model *m, fmi2ValueReference vr, int integer, const char *what) {
  if (vr < FMU_NV && (FMU_VAR[vr].kind == FMU_INTEGER) == integer) return 1;
  say(m, fmi2Error, "%s: no %s variable has value reference %u", what, integer ? "Integer" : "Real", vr);
  return 0;
}

static int settable(model *m, fmi2ValueReference vr, const char *what) {
  const int kind = FMU_VAR[vr].kind;
  if (kind == FMU_INPUT && m->phase != TERMINATED && m->phase != FAILED) return 1;
  if ((kind == FMU_REAL || kind == FMU_INTEGER) && (m->phase == INSTANTIATED || m->phase == INITIALIZING))
    return 1;
  say(m, fmi2Error, "%s: %s cannot be set %s", what, FMU_VAR[vr].name,
      kind == FMU_CALCULATED || kind == FMU_OUTPUT ? "(it is computed)" : "after initialization (variability fixed)");
  return 0;
}

static void start_values(model *m) {
  for (int vr = 0; vr < FMU_NV; ++vr) m->v[vr] = FMU_VAR[vr].start;
  m->du[0] = m->du[1] = 0.0;
  m->k = 0;
  m->outputs_current = 0;
}

/* ---- common functions ---- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
  (void)c, (void)loggingOn, (void)nCategories, (void)categories; /* errors and warnings are always logged */
  return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
  model *m;
  (void)fmuResourceLocation, (void)visible, (void)loggingOn;
  if (!functions || !instanceName) return NULL;
  m = calloc(1, sizeof *m);
  if (!m) return NULL;
  m->cb = *functions;
  m->name = malloc(strlen(instanceName) + 1);
  if (m->name) strcpy(m->name, instanceName);
  if (!m->name || fmuType != fmi2CoSimulation || !fmuGUID || strcmp(fmuGUID, FMU_GUID) != 0) {
    say(m, fmi2Error, "fmi2Instantiate: %s", !m->name ? "out of memory"
        : fmuType != fmi2CoSimulation ? "this FMU is Co-Simulation only" : "the GUID does not match this binary");
    free(m->name);
    free(m);
    return NULL;
  }
  start_values(m);
  m->phase = INSTANTIATED;
  return m;
}

void fmi2FreeInstance(fmi2Component c) {
  if (!c) return;
  free(as_model(c)->name);
  free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
  model *m = as_model(c);
  (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
  if (m->phase != INSTANTIATED) return fail(m, "%s: only before initialization", "fmi2SetupExperiment");
  m->t0 = startTime;
  return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  model *m = as_model(c);
  if (m->phase != INSTANTIATED) return fail(m, "%s: only once, after fmi2Instantiate", "fmi2EnterInitializationMode");
  m->phase = INITIALIZING;
  return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  model *m = as_model(c);
  fmi2Status status;
  if (m->phase != INITIALIZING) return fail(m, "%s: not in initialization mode", "fmi2ExitInitializationMode");
  status = ready(m);
  m->phase = status == fmi2OK ? STEPPING : FAILED;
  return status;
}

fmi2Status fmi2Terminate(fmi2Component c) {
  as_model(c)->phase = TERMINATED;
  return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
  model *m = as_model(c);
  start_values(m);
  m->phase = INSTANTIATED;
  return fmi2OK;
}

/* ---- values ---- */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
  model *m = as_model(c);
  for (size_t i = 0; i < nvr; ++i) {
    if (!valid_vr(m, vr[i], 0, "fmi2GetReal")) return fmi2Error;
    if (FMU_VAR[vr[i]].kind == FMU_OUTPUT || FMU_VAR[vr[i]].kind == FMU_CALCULATED) {
      fmi2Status status = update_outputs(m);
      if (status != fmi2OK) return status;
    }
    value[i] = m->v[vr[i]];
  }
  return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
  model *m = as_model(c);
  for (size_t i = 0; i < nvr; ++i) {
    if (!valid_vr(m, vr[i], 1, "fmi2GetInteger")) return fmi2Error;
    value[i] = (fmi2Integer)m->v[vr[i]];
  }
  return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
  model *m = as_model(c);
  for (size_t i = 0; i < nvr; ++i) {
    if (!valid_vr(m, vr[i], 0, "fmi2SetReal") || !settable(m, vr[i], "fmi2SetReal")) return fmi2Error;
    if (FMU_VAR[vr[i]].kind == FMU_INPUT) {
      if (!isfinite(value[i])) return fail(m, "fmi2SetReal: input %s must be finite", FMU_VAR[vr[i]].name);
      m->du[vr[i] - FMU_W] = 0.0;
    }
    m->v[vr[i]] = value[i];
  }
  m->outputs_current = 0;
  return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
  model *m = as_model(c);
  for (size_t i = 0; i < nvr; ++i) {
    if (!valid_vr(m, vr[i], 1, "fmi2SetInteger") || !settable(m, vr[i], "fmi2SetInteger")) return fmi2Error;
    m->v[vr[i]] = value[i];
  }
  m->outputs_current = 0;
  return fmi2OK;
}

static fmi2Status none(model *m, size_t nvr, const char *what) {
  return nvr == 0 ? fmi2OK : fail(m, "%s: this FMU has no such variables", what);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
  (void)vr, (void)value;
  return none(as_model(c), nvr, "fmi2GetBoolean");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
  (void)vr, (void)value;
  return none(as_model(c), nvr, "fmi2GetString");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
  (void)vr, (void)value;
  return none(as_model(c), nvr, "fmi2SetBoolean");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
  (void)vr, (void)value;
  return none(as_model(c), nvr, "fmi2SetString");
}

/* ---- not supported (canGetAndSetFMUstate, providesDirectionalDerivative are false) ---- */

static fmi2Status unsupported(fmi2Component c, const char *what) {
  return fail(as_model(c), "%s is not supported", what);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
  (void)s;
  return unsupported(c, "fmi2GetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
  (void)s;
  return unsupported(c, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
  (void)s;
  return unsupported(c, "fmi2FreeFMUstate");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
  (void)s, (void)size;
  return unsupported(c, "fmi2SerializedFMUstateSize");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte bytes[], size_t size) {
  (void)s, (void)bytes, (void)size;
  return unsupported(c, "fmi2SerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *s) {
  (void)bytes, (void)size, (void)s;
  return unsupported(c, "fmi2DeSerializeFMUstate");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk, const fmi2Real dk[],
                                        fmi2Real du[]) {
  (void)u, (void)nu, (void)k, (void)nk, (void)dk, (void)du;
  return unsupported(c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
  (void)vr, (void)nvr, (void)order, (void)value;
  return unsupported(c, "fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder is 0)");
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep (doStep is synchronous)"); }

/* ---- co-simulation ---- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
  model *m = as_model(c);
  fmi2Status status = fmi2OK;
  for (size_t i = 0; i < nvr; ++i) {
    if (vr[i] >= FMU_NV || FMU_VAR[vr[i]].kind != FMU_INPUT)
      return fail(m, "fmi2SetRealInputDerivatives: value reference %s is not an input", vr[i] < FMU_NV ? FMU_VAR[vr[i]].name : "(none)");
    if (order[i] < 1) return fail(m, "fmi2SetRealInputDerivatives: the order of %s must be at least 1", FMU_VAR[vr[i]].name);
    if (order[i] > 1) {
      say(m, fmi2Warning, "fmi2SetRealInputDerivatives: derivatives of %s above the first are ignored", FMU_VAR[vr[i]].name);
      status = fmi2Warning;
      continue;
    }
    if (!isfinite(value[i])) return fail(m, "fmi2SetRealInputDerivatives: the derivative of %s must be finite", FMU_VAR[vr[i]].name);
    m->du[vr[i] - FMU_W] = value[i];
  }
  m->outputs_current = 0;
  return status;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
  model *m = as_model(c);
  const double dt = m->v[FMU_DT], h = communicationStepSize;
  const long n = lround(h / dt);
  double stages[6], x_next[NX], carry_next[NC_MAX], *y = &m->v[FMU_Y];
  fmi2Status status;
  (void)noSetFMUStatePriorToCurrentPoint;
  if (m->phase != STEPPING) return fail(m, "%s: not after initialization", "fmi2DoStep");
  if (n < 1 || fabs(n * dt - h) > STEP_TOLERANCE * dt) {
    say(m, fmi2Error, "fmi2DoStep: the communication step %.9g s is not a positive multiple of dt = %.9g s", h, dt);
    return fmi2Error;
  }
  if (fabs(currentCommunicationPoint - now(m)) > STEP_TOLERANCE * dt) {
    say(m, fmi2Error, "fmi2DoStep: the communication point %.9g s is not the FMU's time %.9g s",
        currentCommunicationPoint, now(m));
    return fmi2Error;
  }
  if ((status = ready(m)) != fmi2OK) return status;
  for (long j = 0; j < n; ++j) {
    stages_at(m, j * dt, stages);
    m->st->step(m->x, m->carry, stages, m->d, x_next, carry_next, y);
    if (diverged(x_next, FMU_STATE_BOUND)) status = fmi2Error;
    if (!isfinite(y[FMU_Y_THETA2]) || fabs(y[FMU_Y_THETA2]) > FMU_THETA2_BOUND) status = fmi2Error;
    if (status != fmi2OK) {
      say(m, fmi2Error, "fmi2DoStep: the simulation diverged at t = %.9g s (dt = %g s): reduce dt", now(m), dt);
      m->phase = FAILED;
      m->outputs_current = 0;
      return fmi2Error;
    }
    memcpy(m->x, x_next, sizeof m->x);
    memcpy(m->carry, carry_next, sizeof m->carry);
    m->k += 1;
  }
  m->v[FMU_W] += m->du[0] * n * dt;
  m->v[FMU_W + 1] += m->du[1] * n * dt;
  m->outputs_current = 0;
  return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
  (void)s, (void)value;
  return unsupported(c, "fmi2GetStatus (doStep is synchronous)");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
  if (s != fmi2LastSuccessfulTime) return unsupported(c, "fmi2GetRealStatus of this kind");
  *value = now(as_model(c));
  return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
  (void)s, (void)value;
  return unsupported(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
  if (s != fmi2Terminated) return unsupported(c, "fmi2GetBooleanStatus of this kind");
  *value = fmi2False;
  return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
  (void)s, (void)value;
  return unsupported(c, "fmi2GetStringStatus");
}
