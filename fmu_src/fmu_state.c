/* FMU states: a snapshot of everything that determines the future of an instance, kept in
 * the same fixed layout in memory and when serialized (no pointers, a versioned header and a
 * checksum, so a truncated, corrupted or foreign blob is recognised and refused).
 *
 * The model's hooks (instance.h) make taking and restoring a snapshot consistent: PIGA
 * restarts CVODE at that time point in both the original and the restored instance, so a run
 * continued from a restored state is bit-identical to the run that took the snapshot. */
#include <stdint.h>
#include <string.h>

#include "instance.h"

#define SNAPSHOT_MAGIC 0x41474950u  /* "PIGA" little-endian */
#define SNAPSHOT_VERSION 5u

typedef struct {
    uint32_t magic, version;
    uint64_t size;      /* of the whole snapshot */
    uint64_t checksum;  /* FNV-1a over everything after the header */
} SnapshotHeader;

typedef struct {
    SnapshotHeader header;
    int32_t state, stop_time_defined;
    double time, start_time, stop_time, last_successful_time, rtol;
    ModelData model;  /* the model's data: plain values by its definition (model_data.h) */
    double real[MODEL_N_VR];
    int32_t boolean[MODEL_N_VR];
    int32_t integer[MODEL_N_VR];
} Snapshot;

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

static int refused(Instance *inst, const char *function)
{
    return instance_call_refused(inst, function, MASK_FMUstate);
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

/* Returns NULL if the snapshot is acceptable, else why not. */
static const char *check(const Snapshot *s, size_t size)
{
    if (size < sizeof(SnapshotHeader))
        return "shorter than its header";
    if (s->header.magic != SNAPSHOT_MAGIC)
        return "not a PIGA FMU state";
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
        inst->boolean[i] = s->boolean[i] ? fmi2True : fmi2False;
        inst->integer[i] = s->integer[i];
    }
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *inst = c;
    if (refused(inst, "fmi2GetFMUstate"))
        return fmi2Error;
    if (!FMUstate) {
        log_error(inst, "fmi2GetFMUstate: argument FMUstate is NULL");
        return fmi2Error;
    }
    Snapshot *s = *FMUstate;
    if (!s) {
        s = inst->cb.allocateMemory(1, sizeof *s);
        if (!s) {
            log_error(inst, "fmi2GetFMUstate: out of memory");
            return fmi2Error;
        }
    } else if (check(s, sizeof *s)) {
        log_error(inst, "fmi2GetFMUstate: *FMUstate is neither NULL nor a state of this FMU");
        return fmi2Error;
    }
    capture(inst, s);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    Instance *inst = c;
    if (refused(inst, "fmi2SetFMUstate"))
        return fmi2Error;
    const char *why = FMUstate ? check(FMUstate, sizeof(Snapshot)) : "NULL";
    if (why) {
        log_error(inst, "fmi2SetFMUstate: refused: FMU state %s", why);
        return fmi2Error;
    }
    restore(inst, FMUstate);
    if (model_restored(inst) != 0) {
        inst->state = ST_ERROR;
        return fmi2Error;
    }
    log_event(inst, "fmi2SetFMUstate: restored t = %.17g", inst->time);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *inst = c;
    if (refused(inst, "fmi2FreeFMUstate"))
        return fmi2Error;
    if (!FMUstate || !*FMUstate)
        return fmi2OK;  /* nothing to free */
    inst->cb.freeMemory(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    Instance *inst = c;
    if (refused(inst, "fmi2SerializedFMUstateSize"))
        return fmi2Error;
    if (!FMUstate || !size) {
        log_error(inst, "fmi2SerializedFMUstateSize: NULL argument");
        return fmi2Error;
    }
    *size = sizeof(Snapshot);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    Instance *inst = c;
    if (refused(inst, "fmi2SerializeFMUstate"))
        return fmi2Error;
    const char *why = FMUstate ? check(FMUstate, sizeof(Snapshot)) : "NULL";
    if (why || !serializedState || size < sizeof(Snapshot)) {
        log_error(inst, "fmi2SerializeFMUstate: refused: %s",
                  why ? why : "buffer NULL or smaller than fmi2SerializedFMUstateSize");
        return fmi2Error;
    }
    memcpy(serializedState, FMUstate, sizeof(Snapshot));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    Instance *inst = c;
    if (refused(inst, "fmi2DeSerializeFMUstate"))
        return fmi2Error;
    if (!serializedState || !FMUstate) {
        log_error(inst, "fmi2DeSerializeFMUstate: NULL argument");
        return fmi2Error;
    }
    /* Copy first: the caller's bytes need not be aligned for the snapshot's doubles. */
    Snapshot *s = inst->cb.allocateMemory(1, sizeof *s);
    if (!s) {
        log_error(inst, "fmi2DeSerializeFMUstate: out of memory");
        return fmi2Error;
    }
    memset(s, 0, sizeof *s);
    memcpy(s, serializedState, size < sizeof *s ? size : sizeof *s);
    const char *why = check(s, size);
    if (why) {
        inst->cb.freeMemory(s);
        log_error(inst, "fmi2DeSerializeFMUstate: refused: serialized state %s", why);
        return fmi2Error;
    }
    if (*FMUstate) {
        memcpy(*FMUstate, s, sizeof *s);  /* reuse the caller's state object */
        inst->cb.freeMemory(s);
    } else {
        *FMUstate = s;
    }
    return fmi2OK;
}
