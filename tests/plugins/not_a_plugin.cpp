// A shared library that is not a foresight plugin (no registration function).
extern "C" __attribute__((visibility("default"))) int some_other_library_function() { return 42; }
