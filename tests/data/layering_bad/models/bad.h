// Negative control for check_layering.py: a model including the engine.
#include "calib/engine/job.h"
