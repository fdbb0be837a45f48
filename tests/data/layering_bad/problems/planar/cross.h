// Negative control: a kind including another kind.
#include "problems/skin_touch/skin_touch_builder.h"
