// Frame codecs for the session file (issue 16): filled in by the frame codec work.
#pragma once
