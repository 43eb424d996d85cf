"""Analysis of barrier statistics and migration models (no tissue needed for trap/SGR/walks)."""
