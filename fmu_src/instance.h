/* One FMU instance: FMI state machine, variable values, model state and its solver.
 * Nothing here is global: any number of instances may live in one process. */
#ifndef PIGA_INSTANCE_H
#define PIGA_INSTANCE_H

#include "fmi2Functions.h"

#include "model.h"
#include "noise.h"
#include "solver.h"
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

    double real[PIGA_N_VR];
    fmi2Boolean boolean[PIGA_N_VR];
    fmi2Integer integer[PIGA_N_VR];

    double time, start_time, stop_time, last_successful_time;
    int stop_time_defined;
    double rtol;

    PigaParameters params;    /* fixed after initialization */
    double x[PIGA_NX];        /* model state at `time` */
    BaseMotion motion;        /* inputs of the current communication step */
    int motion_started;       /* motion holds the previous step's inputs */
    int solver_restart;       /* state or inputs jumped since the last step */
    NoiseGenerator noise;     /* pickoff and encoder noise */
    Solver *solver;
} Instance;

void log_message(Instance *inst, fmi2Status status, LogCategory category, const char *fmt,
                 ...) __attribute__((format(printf, 4, 5)));
#define log_error(inst, ...) log_message((inst), fmi2Error, LOG_ERROR, __VA_ARGS__)
#define log_warning(inst, ...) log_message((inst), fmi2Warning, LOG_WARNING, __VA_ARGS__)
#define log_discard(inst, ...) log_message((inst), fmi2Discard, LOG_DISCARD, __VA_ARGS__)
#define log_event(inst, ...) log_message((inst), fmi2OK, LOG_EVENTS, __VA_ARGS__)
#define log_call(inst, ...) log_message((inst), fmi2OK, LOG_ALL, __VA_ARGS__)

/* 1 (with a logged error) if inst is NULL or its state is not in the mask `allowed`. */
int instance_call_refused(Instance *inst, const char *function, unsigned allowed);

/* Name of a log category for fmi2SetDebugLogging; returns 0 if unknown. */
unsigned log_category_from_name(const char *name);

/* Values of the model's parameters and inputs from the variable table. */
void instance_load_parameters(Instance *inst);
/* Model state from the *_start parameters (initialization mode). */
void instance_start_state(Instance *inst);
/* CVODE tolerances from inst->rtol; returns 0 or a CVODE flag. */
int instance_set_tolerances(Instance *inst);
/* Output variables from the model state. */
void instance_update_outputs(Instance *inst);
/* One encoder reading at a communication point: the count (with its noise, drawn only when
 * `draw`) and the velocity increment since the previous reading (none when `first`). */
void instance_encoder_reading(Instance *inst, int first, int draw);
/* Inputs of the step starting at t; applies base-rate jumps; returns 0 or -1. */
int instance_load_motion(Instance *inst, double t);
/* The model's right-hand side and CVODE's messages, for solver_create. */
int instance_rhs(double t, const double *x, double *xdot, void *user);
void instance_solver_message(void *user, int is_warning, const char *function,
                             const char *message);

#endif
