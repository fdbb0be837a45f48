// Negative control: a shared simulator including a kind.
#include "datasets/planar/planar_simulator.h"
