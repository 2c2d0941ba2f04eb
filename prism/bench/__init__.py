"""Benchmarks: each compares against a baseline measured in the same run and returns a JSON-able dict."""
