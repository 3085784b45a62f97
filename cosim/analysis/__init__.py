"""Paper knowledge: predictions of the paper's equations and measurements on simulated results."""
