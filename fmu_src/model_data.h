/* PIGA's per-instance data for the shared FMI layer (see instance.h). */
#ifndef PIGA_MODEL_DATA_H
#define PIGA_MODEL_DATA_H

#include <stdint.h>

#include "model.h"
#include "noise.h"
#include "solver.h"

typedef struct {
    PigaParameters params;    /* fixed after initialization */
    double x[PIGA_NX];        /* model state at the instance's time */
    BaseMotion motion;        /* inputs of the current communication step */
    int32_t motion_started;   /* motion holds the previous step's inputs */
    int32_t solver_restart;   /* state or inputs jumped since the last step */
    NoiseGenerator noise;     /* pickoff and encoder noise */
} ModelData;

typedef struct {
    Solver *solver;
} ModelResources;

#endif
