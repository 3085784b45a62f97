"""What to run: the systems and experiments of the paper, built from the generic master's pieces."""
