/* The version-neutral work of the API calls (core.h): start values, experiment setup,
 * initialization, variable access through the generated variable table, and the guards of
 * the communication step. */
#include <ctype.h>
#include <float.h>
#include <math.h>
#include <string.h>

#include "core.h"

/* The standard's name of a state, for messages. */
static const char *instance_state_name(InstanceState s)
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
    case ST_INTERMEDIATE_UPDATE: return "intermediateUpdateMode";
    }
    return "unknown";
}

static const char *state_name(const Instance *inst, InstanceState s)
{
    return inst->host.state_name ? inst->host.state_name(s) : instance_state_name(s);
}

/* NULL instance, wrong state: both logged where possible and answered with an error. */
int instance_call_checked(Instance *inst, const char *call, unsigned allowed)
{
    if (!inst)
        return 1;
    log_call(inst, "%s", call);
    if (!(inst->state & allowed)) {
        log_error(inst, "%s: not allowed in state %s", call, state_name(inst, inst->state));
        return 1;
    }
    inst->call = call;  /* only for calls it admits: a refused one changes nothing */
    return 0;
}

int instance_null_argument(Instance *inst, const char *call, const char *arg, const void *p)
{
    if (p)
        return 0;
    log_error(inst, "%s: argument %s is NULL", call, arg);
    return 1;
}

static const VariableInfo *variable(unsigned vr, VariableType type)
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
        inst->boolean[vr] = 0;
        inst->integer[vr] = 0;
        if (!MODEL_VARIABLES[vr].name)
            continue;
        if (MODEL_VARIABLES[vr].type == TYPE_REAL)
            inst->real[vr] = MODEL_VARIABLES[vr].start;
        else if (MODEL_VARIABLES[vr].type == TYPE_BOOLEAN)
            inst->boolean[vr] = MODEL_VARIABLES[vr].start != 0.0;
        else
            inst->integer[vr] = (int32_t)MODEL_VARIABLES[vr].start;
    }
    memset(inst->input_derivative, 0, sizeof inst->input_derivative);
    memset(inst->input_derivative_set, 0, sizeof inst->input_derivative_set);
    memset(inst->input_set, 0, sizeof inst->input_set);
    inst->inputs_as_loaded = 0;
    inst->time = inst->start_time = inst->last_successful_time = 0.0;
    inst->stop_time = 0.0;
    inst->stop_time_defined = 0;
    inst->rtol = DEFAULT_RELATIVE_TOLERANCE;
    model_reset(inst);
}

/* The first output that is not a finite number, or NULL: never hand NaN or inf to a master. */
const char *instance_nonfinite_output(const Instance *inst)
{
    /* (x * 0 is 0 for every finite x, NaN for inf and NaN: one test for all, after every
     * step; which one, only where it fails) */
    double any = 0.0;
#pragma GCC unroll 16
    for (int i = 0; i < MODEL_N_REAL_OUTPUTS; i++)
        any += inst->real[MODEL_REAL_OUTPUTS[i]] * 0.0;
    if (any == 0.0)
        return NULL;
    for (int i = 0; i < MODEL_N_REAL_OUTPUTS; i++)
        if (!isfinite(inst->real[MODEL_REAL_OUTPUTS[i]]))
            return MODEL_VARIABLES[MODEL_REAL_OUTPUTS[i]].name;
    return NULL;
}

/* --- life cycle -------------------------------------------------------------------------- */

int instance_name_valid(const char *name)
{
    for (; name && *name; name++)
        if (!isspace((unsigned char)*name))
            return 1;
    return 0;
}

void instance_probe(Instance *probe, const Host *host, const char *name, const char *call)
{
    memset(probe, 0, sizeof *probe);
    probe->host = *host;
    probe->name = (char *)(name && name[0] ? name : MODEL_IDENTIFIER);
    probe->call = call;
    probe->log_enabled = LOG_STATUS_CATEGORIES;
}

int instance_init(Instance *inst, const Host *host, const char *name, int logging_on,
                  Instance *probe)
{
    memset(inst, 0, sizeof *inst);
    inst->host = *host;
    inst->call = probe->call;
    inst->log_enabled = LOG_STATUS_CATEGORIES | (logging_on ? LOG_EVENTS | LOG_ALL : 0u);
    inst->name = host->allocate(host->env, strlen(name) + 1, 1);
    if (inst->name)
        strcpy(inst->name, name);
    if (!inst->name || model_create(inst) != 0) {
        log_error(probe, "%s: out of memory", probe->call);
        instance_release(inst);
        return -1;
    }
    for (int vr = 0; vr < MODEL_N_VR; vr++) {
        const VariableInfo *v = &MODEL_VARIABLES[vr];
        const int real = v->name && v->type == TYPE_REAL;
        const int input = real && v->causality == CAUS_INPUT;
        inst->real_input_lo[vr] = input ? fmax(v->min, -DBL_MAX) : HUGE_VAL;
        inst->real_input_hi[vr] = input ? fmin(v->max, DBL_MAX) : -HUGE_VAL;
        inst->real_readable[vr] = real && v->causality != CAUS_INDEPENDENT;
    }
    set_start_values(inst);
    inst->state = ST_INSTANTIATED;
    return 0;
}

void instance_release(Instance *inst)
{
    model_free(inst);
    if (inst->name)
        inst->host.release(inst->host.env, inst->name);
    inst->name = NULL;
}

void instance_reset(Instance *inst)
{
    set_start_values(inst);
    inst->state = ST_INSTANTIATED;
}

Status instance_set_debug_logging(Instance *inst, int logging_on, size_t n_categories,
                                  const char *const categories[])
{
    if (n_categories == 0) {
        /* all debug categories on or off; status messages stay unless named explicitly */
        inst->log_enabled = LOG_STATUS_CATEGORIES | (logging_on ? LOG_EVENTS | LOG_ALL : 0u);
        return STATUS_OK;
    }
    if (instance_null_argument(inst, inst->call, "categories[]", categories))
        return STATUS_ERROR;
    unsigned bits = 0;
    for (size_t i = 0; i < n_categories; i++) {
        unsigned bit = log_category_from_name(categories[i]);
        if (!bit) {
            log_error(inst, "%s: unknown log category %s", inst->call,
                      categories[i] ? categories[i] : "(NULL)");
            return STATUS_ERROR;
        }
        bits |= bit;
    }
    inst->log_enabled = logging_on ? inst->log_enabled | bits : inst->log_enabled & ~bits;
    return STATUS_OK;
}

Status instance_setup_experiment(Instance *inst, int tolerance_defined, double tolerance,
                                 double start_time, int stop_time_defined, double stop_time)
{
    if (tolerance_defined && !(tolerance >= 1e-14 && tolerance <= 0.1)) {
        log_error(inst, "%s: relative tolerance %g outside [1e-14, 0.1]", inst->call,
                  tolerance);
        return STATUS_ERROR;
    }
    if (!isfinite(start_time) || (stop_time_defined && !(stop_time >= start_time))) {
        log_error(inst, "%s: start time %g / stop time %g are not a valid interval",
                  inst->call, start_time, stop_time);
        return STATUS_ERROR;
    }
    inst->rtol = tolerance_defined ? tolerance : DEFAULT_RELATIVE_TOLERANCE;
    inst->time = inst->start_time = inst->last_successful_time = start_time;
    inst->stop_time_defined = stop_time_defined != 0;
    inst->stop_time = stop_time;
    return STATUS_OK;
}

void instance_enter_initialization(Instance *inst)
{
    inst->state = ST_INITIALIZATION_MODE;
}

Status instance_exit_initialization(Instance *inst)
{
    Status status = model_exit_initialization(inst);
    const char *bad = status == STATUS_ERROR ? NULL : instance_nonfinite_output(inst);
    if (bad) {
        log_error(inst, "%s: output %s is not a finite number; check the parameters and the "
                  "inputs' start values", inst->call, bad);
        status = STATUS_ERROR;
    }
    inst->state = status == STATUS_ERROR ? ST_ERROR : ST_STEP_COMPLETE;
    return status;
}

/* --- variable access ------------------------------------------------------------------- */

/* get_typed and set_typed are inlined with a constant type each, so that the compiler drops
 * the other types' branches from the per-value loops (the masters' per-step calls). */
static inline __attribute__((always_inline)) Status
get_typed(Instance *inst, VariableType type, const unsigned vr[], size_t nvr, void *values)
{
    if (nvr == 0)
        return STATUS_OK;
    if (instance_null_argument(inst, inst->call, "vr[]", vr)
        || instance_null_argument(inst, inst->call, "value[]", values))
        return STATUS_ERROR;
    /* all value references first: a refused call changes nothing, not even the outputs
     * that model_refresh brings up to date */
    for (size_t i = 0; i < nvr; i++)
        if (!variable(vr[i], type)) {
            log_error(inst, "%s: %u is not the value reference of a %s variable", inst->call,
                      vr[i], type_name(type));
            return STATUS_ERROR;
        }
    model_refresh(inst);
    for (size_t i = 0; i < nvr; i++) {
        if (MODEL_VARIABLES[vr[i]].causality == CAUS_INDEPENDENT)
            ((double *)values)[i] = inst->time;  /* (Real by the standards' rule) */
        else if (type == TYPE_REAL)
            ((double *)values)[i] = inst->real[vr[i]];
        else if (type == TYPE_BOOLEAN)
            ((int32_t *)values)[i] = inst->boolean[vr[i]];
        else
            ((int32_t *)values)[i] = inst->integer[vr[i]];
    }
    return STATUS_OK;
}

/* Real variables that read their values, the common call: true if it was that one. */
static int get_reals(Instance *inst, const unsigned vr[], size_t nvr, double values[])
{
    for (size_t i = 0; i < nvr; i++)
        if (!(vr[i] < MODEL_N_VR && inst->real_readable[vr[i]]))
            return 0;
    model_refresh(inst);
    for (size_t i = 0; i < nvr; i++)
        values[i] = inst->real[vr[i]];
    return 1;
}

Status instance_get(Instance *inst, VariableType type, const unsigned vr[], size_t nvr,
                    void *values)
{
    if (type == TYPE_REAL && nvr > 0 && vr && values && get_reals(inst, vr, nvr, values))
        return STATUS_OK;
    switch (type) {
    case TYPE_REAL: return get_typed(inst, TYPE_REAL, vr, nvr, values);
    case TYPE_BOOLEAN: return get_typed(inst, TYPE_BOOLEAN, vr, nvr, values);
    default: return get_typed(inst, TYPE_INTEGER, vr, nvr, values);
    }
}

/* Which variables may be set in which state (FMI 2.0 section 4.2.4 table). */
static int settable(const Instance *inst, const VariableInfo *v)
{
    if (v->causality == CAUS_INPUT)
        return 1;
    if (v->causality != CAUS_PARAMETER || inst->state == ST_INTERMEDIATE_UPDATE)
        return 0;
    if (inst->state & (ST_INSTANTIATED | ST_INITIALIZATION_MODE))
        return v->variability == VAR_FIXED || v->variability == VAR_TUNABLE;
    return v->variability == VAR_TUNABLE;
}

static inline __attribute__((always_inline)) Status
set_typed(Instance *inst, VariableType type, const unsigned vr[], size_t nvr,
          const void *values)
{
    if (nvr == 0)
        return STATUS_OK;
    if (instance_null_argument(inst, inst->call, "vr[]", vr)
        || instance_null_argument(inst, inst->call, "value[]", values))
        return STATUS_ERROR;
    /* Check all values first: a refused call changes nothing. */
    for (size_t i = 0; i < nvr; i++) {
        const VariableInfo *v = variable(vr[i], type);
        if (!v) {
            log_error(inst, "%s: %u is not the value reference of a %s variable", inst->call,
                      vr[i], type_name(type));
            return STATUS_ERROR;
        }
        if (!settable(inst, v)) {
            log_error(inst, "%s: %s cannot be set in state %s", inst->call, v->name,
                      state_name(inst, inst->state));
            return STATUS_ERROR;
        }
        if (type == TYPE_REAL && !isfinite(((const double *)values)[i])) {
            log_discard(inst, "%s: %s = %g refused: not a finite number", inst->call, v->name,
                        ((const double *)values)[i]);
            return STATUS_DISCARD;
        }
        const double x = type == TYPE_REAL ? ((const double *)values)[i]
                       : type == TYPE_INTEGER ? (double)((const int32_t *)values)[i] : 0.0;
        if (variable_excludes(v, x)) {
            log_discard(inst, "%s: %s = %g refused: outside [%g, %g] (modelDescription.xml)",
                        inst->call, v->name, x, v->min, v->max);
            return STATUS_DISCARD;
        }
    }
    /* (the next step sees changes; a master that sets the same values again changes nothing,
     * which the model's inputs_as_loaded keeps) */
    const int intermediate = inst->state == ST_INTERMEDIATE_UPDATE;
    int changed = 0;
    for (size_t i = 0; i < nvr; i++) {
        const unsigned r = vr[i];
        if (MODEL_VARIABLES[r].causality == CAUS_INPUT) {
            changed |= !inst->input_set[r];
            inst->input_set[r] = 1;
        }
        if (intermediate)
            inst->intermediate_set[r] = 1;
        if (type == TYPE_REAL) {
            const double x = ((const double *)values)[i];
            changed |= memcmp(&inst->real[r], &x, sizeof x) != 0;  /* (bits: -0.0 is new) */
            inst->real[r] = x;
        } else {
            int32_t *to = type == TYPE_BOOLEAN ? &inst->boolean[r] : &inst->integer[r];
            const int32_t x = type == TYPE_BOOLEAN ? ((const int32_t *)values)[i] != 0
                                                   : ((const int32_t *)values)[i];
            changed |= *to != x;
            *to = x;
        }
    }
    if (changed)
        inst->inputs_as_loaded = 0;
    return STATUS_OK;
}

/* Real inputs within their ranges, the common call: true if it was that one. */
static int set_real_inputs(Instance *inst, const unsigned vr[], size_t nvr,
                           const double values[])
{
    for (size_t i = 0; i < nvr; i++) {
        const unsigned r = vr[i];
        if (!(r < MODEL_N_VR && values[i] >= inst->real_input_lo[r]
              && values[i] <= inst->real_input_hi[r]))
            return 0;
    }
    const int intermediate = inst->state == ST_INTERMEDIATE_UPDATE;
    int changed = 0;
    for (size_t i = 0; i < nvr; i++) {
        const unsigned r = vr[i];
        changed |= !inst->input_set[r] || memcmp(&inst->real[r], &values[i], sizeof values[i]);
        inst->input_set[r] = 1;
        if (intermediate)
            inst->intermediate_set[r] = 1;
        inst->real[r] = values[i];
    }
    if (changed)
        inst->inputs_as_loaded = 0;
    return 1;
}

Status instance_set(Instance *inst, VariableType type, const unsigned vr[], size_t nvr,
                    const void *values)
{
    if (type == TYPE_REAL && vr && values && set_real_inputs(inst, vr, nvr, values))
        return STATUS_OK;
    switch (type) {
    case TYPE_REAL: return set_typed(inst, TYPE_REAL, vr, nvr, values);
    case TYPE_BOOLEAN: return set_typed(inst, TYPE_BOOLEAN, vr, nvr, values);
    default: return set_typed(inst, TYPE_INTEGER, vr, nvr, values);
    }
}

/* --- input and output derivatives ------------------------------------------------------ */

/* The arguments of a derivative call: the arrays, and each value reference a Real of the
 * causality with an order 1 .. max_order. Logs and returns STATUS_ERROR, else STATUS_OK. */
static Status derivative_arguments(Instance *inst, const unsigned vr[], size_t nvr,
                                   const int32_t order[], const double *values,
                                   Causality causality, int max_order)
{
    if (instance_null_argument(inst, inst->call, "vr[]", vr)
        || instance_null_argument(inst, inst->call, "order[]", order)
        || instance_null_argument(inst, inst->call, "value[]", values))
        return STATUS_ERROR;
    for (size_t i = 0; i < nvr; i++) {
        const VariableInfo *v = variable(vr[i], TYPE_REAL);
        if (!v || v->causality != causality) {
            log_error(inst, "%s: %u is not the value reference of a Real %s", inst->call, vr[i],
                      causality == CAUS_INPUT ? "input" : "output");
            return STATUS_ERROR;
        }
        if (order[i] < 1 || order[i] > max_order) {
            log_error(inst, "%s: order %d of %s is not supported (1 to %d)", inst->call,
                      (int)order[i], v->name, max_order);
            return STATUS_ERROR;
        }
    }
    return STATUS_OK;
}

Status instance_set_input_derivatives(Instance *inst, const unsigned vr[], size_t nvr,
                                      const int32_t order[], const double value[])
{
    if (!MODEL_CAN_INTERPOLATE_INPUTS) {
        log_error(inst, "%s: not provided (canInterpolateInputs is false)", inst->call);
        return STATUS_ERROR;
    }
    if (nvr == 0)
        return STATUS_OK;
    if (derivative_arguments(inst, vr, nvr, order, value, CAUS_INPUT,
                             MAX_INPUT_DERIVATIVE_ORDER) != STATUS_OK)
        return STATUS_ERROR;
    for (size_t i = 0; i < nvr; i++) {
        if (!isfinite(value[i])) {
            log_discard(inst, "%s: derivative of order %d of %s = %g refused: not a finite "
                        "number", inst->call, (int)order[i], MODEL_VARIABLES[vr[i]].name,
                        value[i]);
            return STATUS_DISCARD;
        }
        /* a derivative the model declares an input for (omega's slope is domega) is held to
         * that input's range, as fmi2SetReal holds the input */
        const VariableInfo *b = model_input_derivative_range(vr[i], order[i]);
        if (b && variable_excludes(b, value[i])) {
            log_discard(inst, "%s: derivative of order %d of %s = %.17g refused: outside [%g, "
                        "%g], the declared range of %s (modelDescription.xml)", inst->call,
                        (int)order[i], MODEL_VARIABLES[vr[i]].name, value[i], b->min, b->max,
                        b->name);
            return STATUS_DISCARD;
        }
    }
    for (size_t i = 0; i < nvr; i++) {
        inst->input_derivative[vr[i]][order[i] - 1] = value[i];
        inst->input_derivative_set[vr[i]] |= (uint8_t)(1u << (order[i] - 1));
    }
    inst->inputs_as_loaded = 0;
    return STATUS_OK;
}

Status instance_get_output_derivatives(Instance *inst, const unsigned vr[], size_t nvr,
                                       const int32_t order[], double value[])
{
    if (MODEL_MAX_OUTPUT_DERIVATIVE_ORDER < 1) {
        log_error(inst, "%s: not provided (maxOutputDerivativeOrder is 0)", inst->call);
        return STATUS_ERROR;
    }
    if (nvr == 0)
        return STATUS_OK;
    if (derivative_arguments(inst, vr, nvr, order, value, CAUS_OUTPUT,
                             MODEL_MAX_OUTPUT_DERIVATIVE_ORDER) != STATUS_OK)
        return STATUS_ERROR;
    for (size_t i = 0; i < nvr; i++) {
        double d;
        if (model_output_derivative(inst, vr[i], order[i], &d) != 0) {
            log_error(inst, "%s: the derivative of %s is not known to the model (see the "
                      "output's description)", inst->call, MODEL_VARIABLES[vr[i]].name);
            return STATUS_ERROR;
        }
    }
    for (size_t i = 0; i < nvr; i++)
        model_output_derivative(inst, vr[i], order[i], &value[i]);
    return STATUS_OK;
}

/* --- the communication step ------------------------------------------------------------ */

/* The range over s in [0, h] of c0 + c1 s + c2 s^2 / 2 (with c2 = 0: a line). */
static void polynomial_range(double c0, double c1, double c2, double h, double *lo,
                             double *hi)
{
    const double end = c0 + (c1 + 0.5 * c2 * h) * h;
    *lo = fmin(c0, end);
    *hi = fmax(c0, end);
    if (c2 != 0.0) {
        const double s = -c1 / c2;  /* the vertex */
        if (s > 0.0 && s < h) {
            const double v = c0 + 0.5 * c1 * s;
            *lo = fmin(*lo, v);
            *hi = fmax(*hi, v);
        }
    }
    if (isnan(end)) /* an overflow: outside any range */
        *lo = *hi = NAN;
}

/* Whether the input derivatives set for a step of length h take an input outside its
 * declared range within the step, or its slope outside the range of the input the model
 * declares for it (model_input_derivative_range): the input the master describes is
 * v + d1 s + d2 s^2 / 2 over s in [0, h], with the orders it did not set 0. Logs which. */
static int input_derivatives_leave_range(Instance *inst, double h)
{
    for (int vr = 0; vr < MODEL_N_VR; vr++) {
        const unsigned set = inst->input_derivative_set[vr];
        if (!set)
            continue;
        const VariableInfo *v = &MODEL_VARIABLES[vr];
        const double d1 = set & 1u ? inst->input_derivative[vr][0] : 0.0;
        const double d2 = set & 2u ? inst->input_derivative[vr][1] : 0.0;
        double lo, hi;
        polynomial_range(inst->real[vr], d1, d2, h, &lo, &hi);
        if (variable_excludes(v, lo) || variable_excludes(v, hi)) {
            log_discard(inst, "%s: step of %g s refused: the input derivatives of %s (order 1 "
                        "%g, order 2 %g) take it from %g to [%g, %g] within the step, outside "
                        "[%g, %g] (modelDescription.xml)", inst->call, h, v->name, d1, d2,
                        inst->real[vr], lo, hi, v->min, v->max);
            return 1;
        }
        const VariableInfo *b = model_input_derivative_range((unsigned)vr, 1);
        if (b)
            polynomial_range(d1, d2, 0.0, h, &lo, &hi);
        if (b && (variable_excludes(b, lo) || variable_excludes(b, hi))) {
            log_discard(inst, "%s: step of %g s refused: the input derivatives of %s (order 1 "
                        "%g, order 2 %g) take its slope to [%g, %g] within the step, outside "
                        "[%g, %g], the declared range of %s (modelDescription.xml)", inst->call,
                        h, v->name, d1, d2, lo, hi, b->min, b->max, b->name);
            return 1;
        }
    }
    return 0;
}

/* Whether the master set any input derivative for this step: a word at a time, as most
 * masters set none (the constant-input step's common case). */
static int input_derivatives_given(const Instance *inst)
{
    uint64_t any = 0;
    size_t i = 0;
    for (; i + sizeof any <= MODEL_N_VR; i += sizeof any) {
        uint64_t w;
        memcpy(&w, inst->input_derivative_set + i, sizeof w);
        any |= w;
    }
    for (; i < MODEL_N_VR; i++)
        any |= inst->input_derivative_set[i];
    return any != 0;
}

/* The derivatives used up after a step: the next step's inputs without them are new. */
static void input_derivatives_used_up(Instance *inst, int given)
{
    if (!given)
        return;
    memset(inst->input_derivative_set, 0, sizeof inst->input_derivative_set);
    inst->inputs_as_loaded = 0;
}

int instance_offers_intermediate_update(const Instance *inst)
{
    return inst->host.intermediate_update && inst->state == ST_STEP_COMPLETE;
}

int instance_intermediate_inputs(Instance *inst, double t)
{
    if (!instance_offers_intermediate_update(inst))
        return 0;
    memset(inst->intermediate_set, 0, sizeof inst->intermediate_set);
    if (!(t >= inst->step_start && t <= inst->step_end))
        return 0;
    const char *call = inst->call;  /* the master's calls in between name themselves */
    inst->state = ST_INTERMEDIATE_UPDATE;
    inst->host.intermediate_update(inst->host.env, t);
    inst->state = ST_STEP_COMPLETE;
    inst->call = call;
    int n = 0;
    for (int vr = 0; vr < MODEL_N_VR; vr++)
        n += inst->intermediate_set[vr];
    return n;
}

/* fmax(1.0, x) for the finite times here, without the library call */
static inline double at_least_one(double x)
{
    return x > 1.0 ? x : 1.0;
}

Status instance_do_step(Instance *inst, double t, double h)
{
    /* Masters that accumulate t += h and masters that compute t = k h differ by rounding
     * that grows with the number of steps (TIME_ROUNDING): accept that, nothing larger. */
    const double eps = TIME_ROUNDING * at_least_one(fabs(inst->time));
    if (!isfinite(t) || fabs(t - inst->time) > eps) {
        log_error(inst, "%s: currentCommunicationPoint %.17g is not the FMU's time %.17g",
                  inst->call, t, inst->time);
        return STATUS_ERROR;
    }
    if (!isfinite(h) || !(h > 0.0)) {
        log_error(inst, "%s: communicationStepSize %g must be positive", inst->call, h);
        return STATUS_ERROR;
    }
    /* Any finite positive step is one: the model takes those below its solver's resolution
     * of t its own way (the last step of accumulated time is often 1e-16 .. 1e-13 s). */
    const double t_end = t + h;
    /* (the rounding of a step end near the stop time is relative to the stop time) */
    if (inst->stop_time_defined
        && t_end > inst->stop_time + TIME_ROUNDING * at_least_one(fabs(inst->stop_time))) {
        log_error(inst, "%s: step to %.17g goes past the stop time %.17g", inst->call, t_end,
                  inst->stop_time);
        return STATUS_ERROR;
    }
    inst->time = t;  /* within rounding of the FMU's own time: the master's clock rules */
    /* before anything changes: the step the derivatives describe is known only now */
    const int given = input_derivatives_given(inst);
    if (given && input_derivatives_leave_range(inst, h)) {
        inst->last_successful_time = t;
        inst->state = ST_STEP_FAILED;
        return STATUS_DISCARD;
    }
    if (t_end == t) {  /* h below half an ulp of t: no time passes, nothing changes */
        inst->last_successful_time = t;
        input_derivatives_used_up(inst, given);
        const char *bad = instance_nonfinite_output(inst);  /* (a restored state's) */
        if (bad) {
            log_discard(inst, "%s: output %s is not a finite number at t = %.17g", inst->call,
                        bad, t);
            inst->state = ST_STEP_FAILED;
            return STATUS_DISCARD;
        }
        return STATUS_OK;
    }
    const double t_start = inst->time;
    double reached = t_start;
    inst->step_start = t_start;
    inst->step_end = t_end;
    Status status = model_do_step(inst, t_end, &reached);
    input_derivatives_used_up(inst, given);
    const char *bad = status == STATUS_ERROR ? NULL : instance_nonfinite_output(inst);
    if (bad) {
        log_discard(inst, "%s: output %s is not a finite number at t = %.17g", inst->call,
                    bad, status == STATUS_OK ? t_end : reached);
        status = STATUS_DISCARD;
        reached = t_start;
    }
    if (reached < t_start)  /* time never runs backwards, whatever the model reports */
        reached = t_start;
    if (status == STATUS_ERROR) {
        inst->state = ST_ERROR;
        return STATUS_ERROR;
    }
    inst->time = inst->last_successful_time = status == STATUS_OK ? t_end : reached;
    if (status == STATUS_DISCARD)
        inst->state = ST_STEP_FAILED;
    return status;
}
