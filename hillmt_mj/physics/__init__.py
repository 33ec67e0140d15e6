"""The laws, written once: the muscle's (Hill CE, activation, SEE, drag) and the load's geometry."""
