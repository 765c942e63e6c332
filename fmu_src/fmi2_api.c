/* FMI 2.0 Co-Simulation API of the PIGA FMU: argument and state-machine checks, variable
 * access through the generated variable table, and the communication step. Every call made
 * in a state where the standard does not allow it is rejected with a logged error and leaves
 * the instance as it was. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "instance.h"

/* States in which each function may be called (standard, section 4.2.4). */
#define ANY_INSTANCE_STATE                                                                 \
    (ST_INSTANTIATED | ST_INITIALIZATION_MODE | ST_STEP_COMPLETE | ST_STEP_IN_PROGRESS      \
     | ST_STEP_FAILED | ST_STEP_CANCELED | ST_TERMINATED | ST_ERROR)
#define MASK_SetDebugLogging ANY_INSTANCE_STATE
#define MASK_FreeInstance                                                                   \
    (ST_INSTANTIATED | ST_INITIALIZATION_MODE | ST_STEP_COMPLETE | ST_STEP_FAILED           \
     | ST_STEP_CANCELED | ST_TERMINATED | ST_ERROR)
#define MASK_SetupExperiment ST_INSTANTIATED
#define MASK_EnterInitializationMode ST_INSTANTIATED
#define MASK_ExitInitializationMode ST_INITIALIZATION_MODE
#define MASK_Terminate (ST_STEP_COMPLETE | ST_STEP_FAILED)
#define MASK_Reset MASK_FreeInstance
#define MASK_Get                                                                            \
    (ST_INITIALIZATION_MODE | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_STEP_CANCELED          \
     | ST_TERMINATED | ST_ERROR)
#define MASK_Set (ST_INSTANTIATED | ST_INITIALIZATION_MODE | ST_STEP_COMPLETE)
#define MASK_GetDirectionalDerivative MASK_Get
#define MASK_SetRealInputDerivatives (ST_INSTANTIATED | ST_INITIALIZATION_MODE | ST_STEP_COMPLETE)
#define MASK_GetRealOutputDerivatives                                                       \
    (ST_STEP_COMPLETE | ST_STEP_FAILED | ST_STEP_CANCELED | ST_TERMINATED | ST_ERROR)
#define MASK_DoStep ST_STEP_COMPLETE
#define MASK_CancelStep ST_STEP_IN_PROGRESS
#define MASK_GetStatus (ST_STEP_COMPLETE | ST_STEP_IN_PROGRESS | ST_STEP_FAILED | ST_TERMINATED)

static const char *state_name(InstanceState s)
{
    switch (s) {
    case ST_START_END: return "startAndEnd";
    case ST_INSTANTIATED: return "instantiated";
    case ST_INITIALIZATION_MODE: return "initializationMode";
    case ST_STEP_COMPLETE: return "stepComplete";
    case ST_STEP_IN_PROGRESS: return "stepInProgress";
    case ST_STEP_FAILED: return "stepFailed";
    case ST_STEP_CANCELED: return "stepCanceled";
    case ST_TERMINATED: return "terminated";
    case ST_ERROR: return "error";
    case ST_FATAL: return "fatal";
    }
    return "unknown";
}

/* NULL instance, wrong state: both logged where possible and answered with fmi2Error. */
int instance_call_refused(Instance *inst, const char *function, unsigned allowed)
{
    if (!inst)
        return 1;
    log_call(inst, "%s", function);
    if (!(inst->state & allowed)) {
        log_error(inst, "%s: not allowed in state %s", function, state_name(inst->state));
        return 1;
    }
    return 0;
}

static int null_argument(Instance *inst, const char *function, const char *arg, const void *p)
{
    if (p)
        return 0;
    log_error(inst, "%s: argument %s is NULL", function, arg);
    return 1;
}

static const VariableInfo *variable(fmi2ValueReference vr, VariableType type)
{
    if (vr >= MODEL_N_VR || !MODEL_VARIABLES[vr].name || MODEL_VARIABLES[vr].type != type)
        return NULL;
    return &MODEL_VARIABLES[vr];
}

static const char *type_name(VariableType type)
{
    return type == TYPE_REAL ? "Real" : type == TYPE_BOOLEAN ? "Boolean" : "Integer";
}

static void set_start_values(Instance *inst)
{
    for (int vr = 0; vr < MODEL_N_VR; vr++) {
        inst->real[vr] = 0.0;
        inst->boolean[vr] = fmi2False;
        inst->integer[vr] = 0;
        if (!MODEL_VARIABLES[vr].name)
            continue;
        if (MODEL_VARIABLES[vr].type == TYPE_REAL)
            inst->real[vr] = MODEL_VARIABLES[vr].start;
        else if (MODEL_VARIABLES[vr].type == TYPE_BOOLEAN)
            inst->boolean[vr] = MODEL_VARIABLES[vr].start != 0.0 ? fmi2True : fmi2False;
        else
            inst->integer[vr] = (fmi2Integer)MODEL_VARIABLES[vr].start;
    }
    inst->time = inst->start_time = inst->last_successful_time = 0.0;
    inst->stop_time = 0.0;
    inst->stop_time_defined = 0;
    inst->rtol = DEFAULT_RELATIVE_TOLERANCE;
    model_reset(inst);
}

/* The first output that is not a finite number, or NULL: never hand NaN or inf to a master. */
static const char *nonfinite_output(const Instance *inst)
{
    for (int i = 0; i < MODEL_N_REAL_OUTPUTS; i++)
        if (!isfinite(inst->real[MODEL_REAL_OUTPUTS[i]]))
            return MODEL_VARIABLES[MODEL_REAL_OUTPUTS[i]].name;
    return NULL;
}

/* --- instantiation and lifetime -------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger)
        return NULL;  /* nobody to tell */
    /* A stack instance just for the messages of a refused instantiation. */
    Instance probe;
    memset(&probe, 0, sizeof probe);
    probe.cb = *functions;
    probe.name = (char *)(instanceName && instanceName[0] ? instanceName : "PIGA");
    probe.log_enabled = LOG_STATUS_CATEGORIES;
    if (!functions->allocateMemory || !functions->freeMemory) {
        log_error(&probe, "fmi2Instantiate: allocateMemory and freeMemory callbacks are "
                  "required");
        return NULL;
    }
    if (!instanceName || !instanceName[0]) {
        log_error(&probe, "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        log_error(&probe, "fmi2Instantiate: this FMU supports Co-Simulation only");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        log_error(&probe, "fmi2Instantiate: GUID %s does not match this FMU's %s",
                  fmuGUID ? fmuGUID : "(NULL)", MODEL_GUID);
        return NULL;
    }
    Instance *inst = functions->allocateMemory(1, sizeof *inst);
    if (!inst) {
        log_error(&probe, "fmi2Instantiate: out of memory");
        return NULL;
    }
    memset(inst, 0, sizeof *inst);
    inst->cb = *functions;
    inst->log_enabled = LOG_STATUS_CATEGORIES | (loggingOn ? LOG_EVENTS | LOG_ALL : 0u);
    inst->name = functions->allocateMemory(strlen(instanceName) + 1, 1);
    if (inst->name)
        strcpy(inst->name, instanceName);
    if (!inst->name || model_create(inst) != 0) {
        log_error(&probe, "fmi2Instantiate: out of memory");
        model_free(inst);
        if (inst->name)
            functions->freeMemory(inst->name);
        functions->freeMemory(inst);
        return NULL;
    }
    set_start_values(inst);
    inst->state = ST_INSTANTIATED;
    log_call(inst, "fmi2Instantiate: GUID %s", fmuGUID);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2FreeInstance", MASK_FreeInstance))
        return;
    model_free(inst);
    inst->cb.freeMemory(inst->name);
    inst->cb.freeMemory(inst);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2SetDebugLogging", MASK_SetDebugLogging))
        return fmi2Error;
    if (nCategories == 0) {
        /* all debug categories on or off; status messages stay unless named explicitly */
        inst->log_enabled = LOG_STATUS_CATEGORIES | (loggingOn ? LOG_EVENTS | LOG_ALL : 0u);
        return fmi2OK;
    }
    if (null_argument(inst, "fmi2SetDebugLogging", "categories[]", categories))
        return fmi2Error;
    unsigned bits = 0;
    for (size_t i = 0; i < nCategories; i++) {
        unsigned bit = log_category_from_name(categories[i]);
        if (!bit) {
            log_error(inst, "fmi2SetDebugLogging: unknown log category %s",
                      categories[i] ? categories[i] : "(NULL)");
            return fmi2Error;
        }
        bits |= bit;
    }
    inst->log_enabled = loggingOn ? inst->log_enabled | bits : inst->log_enabled & ~bits;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2SetupExperiment", MASK_SetupExperiment))
        return fmi2Error;
    if (toleranceDefined && !(tolerance >= 1e-14 && tolerance <= 0.1)) {
        log_error(inst, "fmi2SetupExperiment: relative tolerance %g outside [1e-14, 0.1]",
                  tolerance);
        return fmi2Error;
    }
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime))) {
        log_error(inst, "fmi2SetupExperiment: start time %g / stop time %g are not a valid "
                  "interval", startTime, stopTime);
        return fmi2Error;
    }
    inst->rtol = toleranceDefined ? tolerance : DEFAULT_RELATIVE_TOLERANCE;
    inst->time = inst->start_time = inst->last_successful_time = startTime;
    inst->stop_time_defined = stopTimeDefined != fmi2False;
    inst->stop_time = stopTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2EnterInitializationMode", MASK_EnterInitializationMode))
        return fmi2Error;
    inst->state = ST_INITIALIZATION_MODE;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2ExitInitializationMode", MASK_ExitInitializationMode))
        return fmi2Error;
    fmi2Status status = model_exit_initialization(inst);
    const char *bad = status == fmi2Error ? NULL : nonfinite_output(inst);
    if (bad) {
        log_error(inst, "fmi2ExitInitializationMode: output %s is not a finite number; check "
                  "the parameters and the inputs' start values", bad);
        status = fmi2Error;
    }
    inst->state = status == fmi2Error ? ST_ERROR : ST_STEP_COMPLETE;
    return status;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2Terminate", MASK_Terminate))
        return fmi2Error;
    inst->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2Reset", MASK_Reset))
        return fmi2Error;
    set_start_values(inst);
    inst->state = ST_INSTANTIATED;
    return fmi2OK;
}

/* --- variable access ------------------------------------------------------------------- */

static fmi2Status get_values(Instance *inst, const char *function, VariableType type,
                             const fmi2ValueReference vr[], size_t nvr, void *value)
{
    if (instance_call_refused(inst, function, MASK_Get))
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (null_argument(inst, function, "vr[]", vr)
        || null_argument(inst, function, "value[]", value))
        return fmi2Error;
    /* all value references first: a refused call changes nothing, not even the outputs
     * that model_refresh brings up to date */
    for (size_t i = 0; i < nvr; i++)
        if (!variable(vr[i], type)) {
            log_error(inst, "%s: %u is not the value reference of a %s variable", function,
                      (unsigned)vr[i], type_name(type));
            return fmi2Error;
        }
    model_refresh(inst);
    for (size_t i = 0; i < nvr; i++) {
        if (type == TYPE_REAL)
            ((fmi2Real *)value)[i] = inst->real[vr[i]];
        else if (type == TYPE_BOOLEAN)
            ((fmi2Boolean *)value)[i] = inst->boolean[vr[i]];
        else
            ((fmi2Integer *)value)[i] = inst->integer[vr[i]];
    }
    return fmi2OK;
}

/* Which variables may be set in which state (standard, section 4.2.4 table). */
static int settable(const Instance *inst, const VariableInfo *v)
{
    if (v->causality == CAUS_INPUT)
        return 1;
    if (v->causality != CAUS_PARAMETER)
        return 0;
    if (inst->state & (ST_INSTANTIATED | ST_INITIALIZATION_MODE))
        return v->variability == VAR_FIXED || v->variability == VAR_TUNABLE;
    return v->variability == VAR_TUNABLE;
}

static fmi2Status set_values(Instance *inst, const char *function, VariableType type,
                             const fmi2ValueReference vr[], size_t nvr, const void *value)
{
    if (instance_call_refused(inst, function, MASK_Set))
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (null_argument(inst, function, "vr[]", vr)
        || null_argument(inst, function, "value[]", value))
        return fmi2Error;
    /* Check all values first: a refused call changes nothing. */
    for (size_t i = 0; i < nvr; i++) {
        const VariableInfo *v = variable(vr[i], type);
        if (!v) {
            log_error(inst, "%s: %u is not the value reference of a %s variable", function,
                      (unsigned)vr[i], type_name(type));
            return fmi2Error;
        }
        if (!settable(inst, v)) {
            log_error(inst, "%s: %s cannot be set in state %s", function, v->name,
                      state_name(inst->state));
            return fmi2Error;
        }
        if (type == TYPE_REAL && !isfinite(((const fmi2Real *)value)[i])) {
            log_discard(inst, "%s: %s = %g refused: not a finite number", function, v->name,
                        ((const fmi2Real *)value)[i]);
            return fmi2Discard;
        }
        const double x = type == TYPE_REAL ? ((const fmi2Real *)value)[i]
                       : type == TYPE_INTEGER ? (double)((const fmi2Integer *)value)[i] : 0.0;
        if (x < v->min || x > v->max) {
            log_discard(inst, "%s: %s = %g refused: outside [%g, %g] (modelDescription.xml)",
                        function, v->name, x, v->min, v->max);
            return fmi2Discard;
        }
    }
    for (size_t i = 0; i < nvr; i++) {
        if (type == TYPE_REAL)
            inst->real[vr[i]] = ((const fmi2Real *)value)[i];  /* fmi2DoStep sees changes */
        else if (type == TYPE_BOOLEAN)
            inst->boolean[vr[i]] = ((const fmi2Boolean *)value)[i] ? fmi2True : fmi2False;
        else
            inst->integer[vr[i]] = ((const fmi2Integer *)value)[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    return get_values(c, "fmi2GetReal", TYPE_REAL, vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    return get_values(c, "fmi2GetBoolean", TYPE_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    return get_values(c, "fmi2GetInteger", TYPE_INTEGER, vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2GetString", MASK_Get))
        return fmi2Error;
    (void)vr;
    (void)value;
    if (nvr == 0)
        return fmi2OK;
    log_error(inst, "fmi2GetString: this FMU has no String variables");
    return fmi2Error;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    return set_values(c, "fmi2SetReal", TYPE_REAL, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    return set_values(c, "fmi2SetBoolean", TYPE_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    return set_values(c, "fmi2SetInteger", TYPE_INTEGER, vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2SetString", MASK_Set))
        return fmi2Error;
    (void)vr;
    (void)value;
    if (nvr == 0)
        return fmi2OK;
    log_error(inst, "fmi2SetString: this FMU has no String variables");
    return fmi2Error;
}

/* --- capabilities this FMU does not claim ---------------------------------------------- */

static fmi2Status not_provided(Instance *inst, const char *function, unsigned mask,
                               const char *why)
{
    if (instance_call_refused(inst, function, mask))
        return fmi2Error;
    log_error(inst, "%s: not provided (%s)", function, why);
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return not_provided(c, "fmi2GetDirectionalDerivative", MASK_GetDirectionalDerivative,
                        "providesDirectionalDerivative is false");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_provided(c, "fmi2SetRealInputDerivatives", MASK_SetRealInputDerivatives,
                        "canInterpolateInputs is false; the angular-acceleration inputs "
                        "domega_* drive the first-order hold of the base rate");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_provided(c, "fmi2GetRealOutputDerivatives", MASK_GetRealOutputDerivatives,
                        "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return not_provided(c, "fmi2CancelStep", MASK_CancelStep,
                        "fmi2DoStep is synchronous");
}

/* --- the communication step ------------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (instance_call_refused(inst, "fmi2DoStep", MASK_DoStep))
        return fmi2Error;
    const double t = currentCommunicationPoint, h = communicationStepSize;
    /* Masters that accumulate t += h and masters that compute t = k h differ by rounding
     * that grows with the number of steps; accept that, reject anything larger. */
    const double eps = 1e-9 * fmax(1.0, fabs(inst->time));
    if (!isfinite(t) || fabs(t - inst->time) > eps) {
        log_error(inst, "fmi2DoStep: currentCommunicationPoint %.17g is not the FMU's time "
                  "%.17g", t, inst->time);
        return fmi2Error;
    }
    if (!isfinite(h) || !(h > 0.0)) {
        log_error(inst, "fmi2DoStep: communicationStepSize %g must be positive", h);
        return fmi2Error;
    }
    /* Steps far below the solver's resolution of t are no steps: CVODE cannot take them. */
    if (h < 1e-12 * fmax(1.0, fabs(t))) {
        log_error(inst, "fmi2DoStep: communicationStepSize %g is too small at t = %.17g", h, t);
        return fmi2Error;
    }
    const double t_end = t + h;
    if (inst->stop_time_defined && t_end > inst->stop_time + eps) {
        log_error(inst, "fmi2DoStep: step to %.17g goes past the stop time %.17g", t_end,
                  inst->stop_time);
        return fmi2Error;
    }
    inst->time = t;  /* within rounding of the FMU's own time: the master's clock rules */
    const double t_start = inst->time;
    double reached = t_start;
    fmi2Status status = model_do_step(inst, t_end, &reached);
    const char *bad = status == fmi2Error ? NULL : nonfinite_output(inst);
    if (bad) {
        log_discard(inst, "fmi2DoStep: output %s is not a finite number at t = %.17g",
                    bad, status == fmi2OK ? t_end : reached);
        status = fmi2Discard;
        reached = t_start;
    }
    if (reached < t_start)  /* time never runs backwards, whatever the model reports */
        reached = t_start;
    if (status == fmi2Error) {
        inst->state = ST_ERROR;
        return fmi2Error;
    }
    inst->time = inst->last_successful_time = status == fmi2OK ? t_end : reached;
    if (status == fmi2Discard)
        inst->state = ST_STEP_FAILED;
    return status;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2GetStatus", MASK_GetStatus)
        || null_argument(inst, "fmi2GetStatus", "value", value))
        return fmi2Error;
    if (s == fmi2DoStepStatus) {
        /* Only meaningful while an asynchronous step is pending; never the case here. */
        log_discard(inst, "fmi2GetStatus: fmi2DoStepStatus needs an asynchronous fmi2DoStep");
        return fmi2Discard;
    }
    log_discard(inst, "fmi2GetStatus: status kind %d has no fmi2Status value", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2GetRealStatus", MASK_GetStatus)
        || null_argument(inst, "fmi2GetRealStatus", "value", value))
        return fmi2Error;
    if (s != fmi2LastSuccessfulTime) {
        log_discard(inst, "fmi2GetRealStatus: status kind %d has no Real value", (int)s);
        return fmi2Discard;
    }
    *value = inst->last_successful_time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2GetIntegerStatus", MASK_GetStatus))
        return fmi2Error;
    (void)value;
    log_discard(inst, "fmi2GetIntegerStatus: status kind %d has no Integer value", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2GetBooleanStatus", MASK_GetStatus)
        || null_argument(inst, "fmi2GetBooleanStatus", "value", value))
        return fmi2Error;
    if (s != fmi2Terminated) {
        log_discard(inst, "fmi2GetBooleanStatus: status kind %d has no Boolean value", (int)s);
        return fmi2Discard;
    }
    *value = fmi2False;  /* the FMU never asks to end the simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    Instance *inst = c;
    if (instance_call_refused(inst, "fmi2GetStringStatus", MASK_GetStatus))
        return fmi2Error;
    (void)value;
    log_discard(inst, "fmi2GetStringStatus: status kind %d has no String value", (int)s);
    return fmi2Discard;
}
