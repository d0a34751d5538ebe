// A shared library that is not an Interfero mode: it has no entry point.
extern "C" __attribute__((visibility("default"))) int not_a_mode() { return 42; }
