# filled in by the module's work
