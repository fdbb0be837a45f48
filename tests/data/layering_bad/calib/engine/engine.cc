// Negative control: the engine including a kind.
#include "problems/planar/planar_kind.h"
