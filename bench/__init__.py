"""Benchmarks with published numbers (see bench/README.md); run by hand, never as tests."""
