#include "core/record/frame_codec.h"
