// MCAP writer (issue 16): filled in by the MCAP work.
#pragma once
