"""Benchmarks of kernel_drake (not installed): timings side by side with the all-C++ reference,
profiling and scaling."""
