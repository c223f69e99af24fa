"""The house itself: import rules, old paths, packaging, style, benchmarks and notebooks."""
