"""The platform under it: Taichi's initialisation, the memoised frontend, the GPU probe, which loops
run serially on a CPU, warm runs, and where the scenes and tools are."""
