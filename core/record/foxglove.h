// Foxglove well-known schemas and their JSON messages (issue 16): filled in by the MCAP work.
#pragma once
