// (a source for the target; never built)
