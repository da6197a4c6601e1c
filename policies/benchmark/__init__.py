"""The benchmark's machinery: the evaluation protocol, jobs and executors, reporting,
provenance, progress lines, atomic files and command lines."""
