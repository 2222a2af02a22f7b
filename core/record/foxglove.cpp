#include "core/record/foxglove.h"
