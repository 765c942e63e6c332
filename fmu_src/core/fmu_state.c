/* FMU states (core.h): a snapshot of everything that determines the future of an instance, kept in
 * the same fixed layout in memory and when serialized (no pointers, a versioned header and a
 * checksum, so a truncated, corrupted or foreign blob is recognised and refused).
 *
 * The model's hooks (instance.h) make taking and restoring a snapshot consistent: PIGA
 * restarts CVODE at that time point in both the original and the restored instance, so a run
 * continued from a restored state is bit-identical to the run that took the snapshot. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "core.h"
#include "fmu_state.h"

static uint64_t fnv1a(const void *data, size_t n)
{
    const unsigned char *p = data;
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    return h;
}

static uint64_t payload_checksum(const Snapshot *s)
{
    return fnv1a((const unsigned char *)s + sizeof s->header, sizeof *s - sizeof s->header);
}

static void capture(Instance *inst, Snapshot *s)
{
    memset(s, 0, sizeof *s);
    s->state = (int32_t)inst->state;
    s->stop_time_defined = inst->stop_time_defined;
    model_snapshot_taken(inst);  /* before the copy: the snapshot and the original agree */
    memcpy(&s->model, &inst->model, sizeof s->model);
    s->time = inst->time;
    s->start_time = inst->start_time;
    s->stop_time = inst->stop_time;
    s->last_successful_time = inst->last_successful_time;
    s->rtol = inst->rtol;
    memcpy(s->real, inst->real, sizeof s->real);
    for (int i = 0; i < MODEL_N_VR; i++) {
        s->boolean[i] = inst->boolean[i];
        s->integer[i] = inst->integer[i];
    }
    memcpy(s->input_derivative, inst->input_derivative, sizeof s->input_derivative);
    memcpy(s->input_derivative_set, inst->input_derivative_set, sizeof s->input_derivative_set);
    memcpy(s->input_set, inst->input_set, sizeof s->input_set);
    s->header.magic = SNAPSHOT_MAGIC;
    s->header.version = SNAPSHOT_VERSION;
    s->header.size = sizeof *s;
    s->header.checksum = payload_checksum(s);
}

static int valid_state(int32_t state)
{
    /* states this synchronous FMU can be in (never stepInProgress or stepCanceled) */
    const int32_t reachable = ST_INSTANTIATED | ST_INITIALIZATION_MODE | ST_STEP_COMPLETE
                            | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR;
    return state > 0 && (state & (state - 1)) == 0 && (state & reachable);
}

/* A checksum only proves that the bytes are the ones written: a serialized blob forged with
 * a recomputed checksum must still hold values this FMU could have produced. Checked where a
 * blob comes in from outside (fmi2DeSerializeFMUstate); a state object the FMU gave out holds
 * what the instance held, whatever that was (an instance in the error state may hold
 * anything). The rules are those the FMU keeps: in every state, and between steps. */
static const char *values_invalid(const Snapshot *s)
{
    const double times[] = {s->time, s->start_time, s->last_successful_time, s->rtol};
    for (size_t i = 0; i < sizeof times / sizeof times[0]; i++)
        if (!isfinite(times[i]))
            return "holds a time or tolerance that is not a finite number";
    if (!(s->rtol >= 1e-14 && s->rtol <= 0.1))
        return "holds a tolerance outside [1e-14, 0.1]";
    if (s->stop_time_defined != 0 && s->stop_time_defined != 1)
        return "holds an invalid stop-time flag";
    if (s->stop_time_defined && !(isfinite(s->stop_time) && s->stop_time >= s->start_time))
        return "holds an invalid stop time";
    for (int i = 0; i < MODEL_N_VR; i++) {
        const VariableInfo *v = &MODEL_VARIABLES[i];
        /* inputs and parameters are checked when set; outputs may be anything in an
         * initialization that the parameters make fail */
        if (v->name && v->causality != CAUS_OUTPUT && !isfinite(s->real[i]))
            return "holds an input or parameter that is not a finite number";
        for (int k = 0; k < MAX_INPUT_DERIVATIVE_ORDER; k++) {
            if (!isfinite(s->input_derivative[i][k]))
                return "holds an input derivative that is not a finite number";
            const VariableInfo *b = model_input_derivative_range((unsigned)i, k + 1);
            if (b && variable_excludes(b, s->input_derivative[i][k]))
                return "holds an input derivative outside the declared range of its input";
        }
        /* as Set* checks them: what it refuses, no state holds */
        if (!v->name || (v->causality != CAUS_INPUT && v->causality != CAUS_PARAMETER))
            continue;
        if (v->type == TYPE_BOOLEAN && s->boolean[i] != 0 && s->boolean[i] != 1)
            return "holds a Boolean that is neither 0 nor 1";
        const double x = v->type == TYPE_REAL ? s->real[i]
                       : v->type == TYPE_INTEGER ? (double)s->integer[i] : 0.0;
        if (v->type != TYPE_BOOLEAN && variable_excludes(v, x))
            return "holds an input or parameter outside its declared range";
    }
    /* after initialization the model works with what it derived from the parameters then */
    if ((s->state & (ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED))) {
        const char *why = model_variables_disagree(&s->model, s->real, s->integer, s->boolean);
        if (why)
            return why;
    }
    if (s->state != ST_STEP_COMPLETE)  /* after a failed step anything may be left */
        return NULL;
    const double eps = TIME_ROUNDING * fmax(1.0, fmax(fabs(s->time), fabs(s->start_time)));
    if (s->last_successful_time != s->time || s->time < s->start_time - eps)
        return "holds times that do not agree (time, start time, last successful time)";
    if (s->stop_time_defined
        && s->time > s->stop_time + TIME_ROUNDING * fmax(1.0, fabs(s->stop_time)))
        return "holds a time past its stop time";
    return model_state_invalid(&s->model, s->time);
}

/* Returns NULL if the snapshot is acceptable, else why not. */
static const char *check(const Snapshot *s, size_t size)
{
    if (size < sizeof(SnapshotHeader))
        return "shorter than its header";
    if (s->header.magic != SNAPSHOT_MAGIC)
        return "not a " MODEL_IDENTIFIER " FMU state";
    if (s->header.version != SNAPSHOT_VERSION)
        return "written by another version of this FMU";
    if (s->header.size != sizeof *s || size != sizeof *s)
        return "size does not match";
    if (s->header.checksum != payload_checksum(s))
        return "checksum mismatch (corrupted)";
    if (!valid_state(s->state))
        return "holds an invalid instance state";
    return NULL;
}

static void restore(Instance *inst, const Snapshot *s)
{
    inst->state = (InstanceState)s->state;
    inst->stop_time_defined = s->stop_time_defined;
    memcpy(&inst->model, &s->model, sizeof inst->model);
    inst->time = s->time;
    inst->start_time = s->start_time;
    inst->stop_time = s->stop_time;
    inst->last_successful_time = s->last_successful_time;
    inst->rtol = s->rtol;
    memcpy(inst->real, s->real, sizeof s->real);
    for (int i = 0; i < MODEL_N_VR; i++) {
        inst->boolean[i] = s->boolean[i] != 0;
        inst->integer[i] = s->integer[i];
        inst->input_derivative_set[i] = s->input_derivative_set[i];
        inst->input_set[i] = s->input_set[i] != 0;
    }
    memcpy(inst->input_derivative, s->input_derivative, sizeof s->input_derivative);
    inst->inputs_as_loaded = 0;
}

Status instance_get_fmu_state(Instance *inst, void **state)
{
    if (instance_null_argument(inst, inst->call, "FMUstate", state))
        return STATUS_ERROR;
    Snapshot *s = *state;
    if (!s) {
        s = inst->host.allocate(inst->host.env, 1, sizeof *s);
        if (!s) {
            log_error(inst, "%s: out of memory", inst->call);
            return STATUS_ERROR;
        }
    } else if (check(s, sizeof *s)) {
        log_error(inst, "%s: *FMUstate is neither NULL nor a state of this FMU", inst->call);
        return STATUS_ERROR;
    }
    capture(inst, s);
    *state = s;
    return STATUS_OK;
}

Status instance_set_fmu_state(Instance *inst, const void *state)
{
    const char *why = state ? check(state, sizeof(Snapshot)) : "NULL";
    if (why) {
        log_error(inst, "%s: refused: FMU state %s", inst->call, why);
        return STATUS_ERROR;
    }
    restore(inst, state);
    if (model_restored(inst) != 0) {
        inst->state = ST_ERROR;
        return STATUS_ERROR;
    }
    /* (a state the FMU took has finite outputs between steps; a forged one may not) */
    const char *bad = inst->state == ST_STEP_COMPLETE ? instance_nonfinite_output(inst) : NULL;
    if (bad) {
        log_error(inst, "%s: refused: the restored state gives output %s that is not a "
                  "finite number", inst->call, bad);
        inst->state = ST_ERROR;
        return STATUS_ERROR;
    }
    log_event(inst, "%s: restored t = %.17g", inst->call, inst->time);
    return STATUS_OK;
}

void instance_free_fmu_state(Instance *inst, void **state)
{
    if (!state || !*state)
        return;  /* nothing to free */
    inst->host.release(inst->host.env, *state);
    *state = NULL;
}

Status instance_fmu_state_size(Instance *inst, const void *state, size_t *size)
{
    if (!state || !size) {
        log_error(inst, "%s: NULL argument", inst->call);
        return STATUS_ERROR;
    }
    *size = sizeof(Snapshot);
    return STATUS_OK;
}

Status instance_serialize_fmu_state(Instance *inst, const void *state, void *bytes,
                                    size_t size)
{
    const char *why = state ? check(state, sizeof(Snapshot)) : "NULL";
    if (why || !bytes || size < sizeof(Snapshot)) {
        log_error(inst, "%s: refused: %s", inst->call,
                  why ? why : "buffer NULL or smaller than the serialized state size");
        return STATUS_ERROR;
    }
    memcpy(bytes, state, sizeof(Snapshot));
    return STATUS_OK;
}

Status instance_deserialize_fmu_state(Instance *inst, const void *bytes, size_t size,
                                      void **state)
{
    if (!bytes || !state) {
        log_error(inst, "%s: NULL argument", inst->call);
        return STATUS_ERROR;
    }
    /* Copy first: the caller's bytes need not be aligned for the snapshot's doubles. */
    Snapshot *s = inst->host.allocate(inst->host.env, 1, sizeof *s);
    if (!s) {
        log_error(inst, "%s: out of memory", inst->call);
        return STATUS_ERROR;
    }
    memset(s, 0, sizeof *s);
    memcpy(s, bytes, size < sizeof *s ? size : sizeof *s);
    const char *why = check(s, size);
    if (!why)
        why = values_invalid(s);
    if (why) {
        inst->host.release(inst->host.env, s);
        log_error(inst, "%s: refused: serialized state %s", inst->call, why);
        return STATUS_ERROR;
    }
    if (*state) {
        memcpy(*state, s, sizeof *s);  /* reuse the caller's state object */
        inst->host.release(inst->host.env, s);
    } else {
        *state = s;
    }
    return STATUS_OK;
}
