"""Running a case: the run loop every scene shares, the command line, Ctrl-C and SIGTERM, progress,
the output files and pictures, the stability diagnostics, and the `taichi-sph` command."""
