// Implemented by the core issue.
