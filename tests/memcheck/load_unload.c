/* load_unload: N times dlopen an FMU's binary, run one co-simulation lifecycle, dlclose it.
 *
 *   load_unload LIBRARY GUID OUTPUT_VR CYCLES STEPS
 *
 * Each cycle: dlopen(LIBRARY), resolve the functions, fmi2Instantiate (NULL resource location),
 * fmi2SetupExperiment, fmi2EnterInitializationMode, fmi2GetReal of the Real output OUTPUT_VR in
 * Initialization Mode, fmi2ExitInitializationMode, STEPS x fmi2DoStep(0.01 s), fmi2GetReal of
 * OUTPUT_VR, fmi2Terminate, fmi2FreeInstance, dlclose, and a check that the library really was
 * unmapped (dlopen with RTLD_NOLOAD finds nothing; else exit 3: a library that stays loaded would
 * keep its allocations reachable and hide a leak). Every call must return fmi2OK (else exit 1).
 * Run under `valgrind --leak-check=full`: whatever the library allocates and does not free
 * before dlclose shows as "definitely lost" (the pointers to it are unmapped with the library).
 * Prints "cycles N ok" at the end. Plain C with the FMI 2.0 types written out (no headers). */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void *fmi2Component;
typedef int fmi2Status; /* fmi2OK = 0 */
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

static void logger(void *env, const char *name, fmi2Status status, const char *category,
                   const char *message, ...) {
    (void)env;
    if (status == 0) return; /* info messages: not needed */
    va_list ap;
    va_start(ap, message);
    fprintf(stderr, "[%s %d %s] ", name ? name : "", status, category ? category : "");
    vfprintf(stderr, message, ap);
    fputc('\n', stderr);
    va_end(ap);
}

typedef fmi2Component (*Instantiate)(const char *, int, const char *, const char *,
                                     const fmi2CallbackFunctions *, int, int);
typedef fmi2Status (*Setup)(fmi2Component, int, double, double, int, double);
typedef fmi2Status (*Mode)(fmi2Component);
typedef fmi2Status (*GetReal)(fmi2Component, const unsigned *, size_t, double *);
typedef fmi2Status (*DoStep)(fmi2Component, double, double, int);
typedef void (*Free)(fmi2Component);

static void *sym(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "dlsym %s: %s\n", name, dlerror());
        exit(1);
    }
    return p;
}

static void check(fmi2Status s, const char *what, int cycle) {
    if (s != 0) {
        fprintf(stderr, "cycle %d: %s returned %d\n", cycle, what, s);
        exit(1);
    }
}

int main(int argc, char **argv) {
    if (argc != 6) {
        fprintf(stderr, "usage: %s LIBRARY GUID OUTPUT_VR CYCLES STEPS\n", argv[0]);
        return 2;
    }
    const char *so = argv[1], *guid = argv[2];
    unsigned vr = (unsigned)strtoul(argv[3], NULL, 10);
    int cycles = atoi(argv[4]), steps = atoi(argv[5]);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    for (int k = 0; k < cycles; k++) {
        void *lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
        if (!lib) {
            fprintf(stderr, "dlopen %s: %s\n", so, dlerror());
            return 1;
        }
        Instantiate inst = (Instantiate)sym(lib, "fmi2Instantiate");
        Setup setup = (Setup)sym(lib, "fmi2SetupExperiment");
        Mode enter = (Mode)sym(lib, "fmi2EnterInitializationMode");
        Mode exit_ = (Mode)sym(lib, "fmi2ExitInitializationMode");
        Mode term = (Mode)sym(lib, "fmi2Terminate");
        GetReal get = (GetReal)sym(lib, "fmi2GetReal");
        DoStep step = (DoStep)sym(lib, "fmi2DoStep");
        Free free_ = (Free)sym(lib, "fmi2FreeInstance");
        fmi2Component c = inst("load_unload", 1 /* fmi2CoSimulation */, guid, NULL, &cb, 0, 0);
        if (!c) {
            fprintf(stderr, "cycle %d: fmi2Instantiate returned NULL\n", k);
            return 1;
        }
        check(setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment", k);
        check(enter(c), "fmi2EnterInitializationMode", k);
        double y = 0.0;
        check(get(c, &vr, 1, &y), "fmi2GetReal in Initialization Mode", k);
        check(exit_(c), "fmi2ExitInitializationMode", k);
        for (int i = 0; i < steps; i++) check(step(c, 0.01 * i, 0.01, 1), "fmi2DoStep", k);
        check(get(c, &vr, 1, &y), "fmi2GetReal after the steps", k);
        check(term(c), "fmi2Terminate", k);
        free_(c);
        if (dlclose(lib) != 0) {
            fprintf(stderr, "dlclose: %s\n", dlerror());
            return 1;
        }
        if (dlopen(so, RTLD_NOW | RTLD_NOLOAD)) {
            fprintf(stderr, "cycle %d: %s is still loaded after dlclose\n", k, so);
            return 3;
        }
    }
    printf("cycles %d ok\n", cycles);
    return 0;
}
