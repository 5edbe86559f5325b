"""Re-checking a run: another machine's metric files against the committed ones, claim by claim."""
