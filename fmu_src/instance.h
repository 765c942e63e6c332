/* One FMU instance of the shared FMI layer (fmi2_api.c, fmu_state.c, logging.c): the FMI
 * state machine, the variable values and the model's own data, which each model defines in
 * its model_data.h and drives through the hooks declared below (its model_glue.c).
 * Nothing here is global: any number of instances may live in one process. */
#ifndef FMU_INSTANCE_H
#define FMU_INSTANCE_H

#include "fmi2Functions.h"

#include <model_data.h>  /* the model's: angle brackets, so the -I order of its build decides */
#include "variables.h"

/* FMI 2.0 Co-Simulation states (standard section 4.2.4), as bits for call masks. */
typedef enum {
    ST_START_END = 1 << 0,
    ST_INSTANTIATED = 1 << 1,
    ST_INITIALIZATION_MODE = 1 << 2,
    ST_STEP_COMPLETE = 1 << 3,
    ST_STEP_IN_PROGRESS = 1 << 4,  /* asynchronous doStep only: never entered */
    ST_STEP_FAILED = 1 << 5,
    ST_STEP_CANCELED = 1 << 6,     /* asynchronous doStep only: never entered */
    ST_TERMINATED = 1 << 7,
    ST_ERROR = 1 << 8,
    ST_FATAL = 1 << 9,
} InstanceState;

/* States in which FMU states may be taken, restored, freed and (de)serialized. */
#define MASK_FMUstate                                                                       \
    (ST_INSTANTIATED | ST_INITIALIZATION_MODE | ST_STEP_COMPLETE | ST_STEP_FAILED           \
     | ST_STEP_CANCELED | ST_TERMINATED | ST_ERROR)

/* Log categories (names in logging.c, declared in <LogCategories> of modelDescription.xml). */
typedef enum {
    LOG_ERROR = 1 << 0,    /* logStatusError */
    LOG_WARNING = 1 << 1,  /* logStatusWarning */
    LOG_EVENTS = 1 << 2,   /* logEvents */
    LOG_ALL = 1 << 3,      /* logAll */
    LOG_DISCARD = 1 << 4,  /* logStatusDiscard */
} LogCategory;

/* Logged unless switched off by name: without them a refused call would be unexplained. */
#define LOG_STATUS_CATEGORIES (LOG_ERROR | LOG_WARNING | LOG_DISCARD)

#define DEFAULT_RELATIVE_TOLERANCE 1e-8

typedef struct {
    fmi2CallbackFunctions cb;
    char *name;
    InstanceState state;
    unsigned log_enabled;  /* LogCategory bits */

    double real[MODEL_N_VR];
    fmi2Boolean boolean[MODEL_N_VR];
    fmi2Integer integer[MODEL_N_VR];

    double time, start_time, stop_time, last_successful_time;
    int stop_time_defined;
    double rtol;

    ModelData model;          /* all of the model's state: part of FMU states, no pointers */
    ModelResources res;       /* created once per instance, not part of FMU states */
} Instance;

void log_message(Instance *inst, fmi2Status status, LogCategory category, const char *fmt,
                 ...) __attribute__((format(printf, 4, 5)));
#define log_error(inst, ...) log_message((inst), fmi2Error, LOG_ERROR, __VA_ARGS__)
#define log_warning(inst, ...) log_message((inst), fmi2Warning, LOG_WARNING, __VA_ARGS__)
#define log_discard(inst, ...) log_message((inst), fmi2Discard, LOG_DISCARD, __VA_ARGS__)
#define log_event(inst, ...) log_message((inst), fmi2OK, LOG_EVENTS, __VA_ARGS__)
/* API call traces: checked here, as every call makes one */
#define log_call(inst, ...)                                                                \
    do {                                                                                   \
        if ((inst)->log_enabled & LOG_ALL)                                                 \
            log_message((inst), fmi2OK, LOG_ALL, __VA_ARGS__);                             \
    } while (0)

/* 1 (with a logged error) if inst is NULL or its state is not in the mask `allowed`. */
int instance_call_refused(Instance *inst, const char *function, unsigned allowed);

/* Name of a log category for fmi2SetDebugLogging; returns 0 if unknown. */
unsigned log_category_from_name(const char *name);

/* --- model hooks: what the shared FMI layer asks of a model (model_glue.c) ------------- */

/* Create / free the per-instance resources; create returns 0, or -1 when out of memory. */
int model_create(Instance *inst);
void model_free(Instance *inst);
/* The model's part of the start values (fmi2Instantiate, fmi2Reset). */
void model_reset(Instance *inst);
/* Bring outputs up to date before fmi2Get* (e.g. in initialization mode). */
void model_refresh(Instance *inst);
/* Check the parameters and prepare the first step; logs, returns OK, Warning or Error. */
fmi2Status model_exit_initialization(Instance *inst);
/* Advance from inst->time to t_end; *reached is where the model got to. Logs its failures
 * and returns fmi2OK, fmi2Discard (stopped early) or fmi2Error (unusable). */
fmi2Status model_do_step(Instance *inst, double t_end, double *reached);
/* After fmi2GetFMUstate took a snapshot (called before the copy) and after
 * fmi2SetFMUstate restored one; restored returns 0, or -1 after logging. */
void model_snapshot_taken(Instance *inst);
int model_restored(Instance *inst);

#endif
