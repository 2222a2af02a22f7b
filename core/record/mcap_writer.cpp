#include "core/record/mcap_writer.h"
