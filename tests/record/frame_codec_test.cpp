// Frame codec tests (issue 16).
