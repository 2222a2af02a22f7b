// MCAP writer tests (issue 16).
