/* A plain C importer of QuadrupedCpg's binary, one source for both platforms
 * (tests/windows/run.py): built with x86_64-w64-mingw32-gcc it loads
 * binaries/win64/QuadrupedCpg.dll under Wine (LoadLibrary), built with gcc it
 * loads binaries/linux64/QuadrupedCpg.so (dlopen). run.py compares the two
 * transcripts, so both platforms run the same program on the same inputs.
 *
 *     driver LIBRARY PLAN [STATE]
 *
 * PLAN: the value references, written by run.py. STATE: a serialized FMU state
 * from another run (the other platform's), deserialized and run on from.
 *
 * The sequence: every FMI 2.0 symbol resolved; a wrong GUID refused;
 * instantiate, set up, mu and gait set in Initialization Mode; 1,000 steps of
 * 1 ms with measured pitch and joint angles set before each; every Real and
 * Boolean output after each step; at step 700 the FMU state got and
 * serialized; the last 300 steps run again from that state in memory and from
 * its deserialized bytes (both must repeat the first run bit for bit); with
 * STATE, the last 300 steps from that state too; an out-of-range value refused
 * through the logger, and the instance stepping on; terminate, free. Standard
 * output is the transcript: every double as its 64 bits in hex, the serialized
 * state in hex, each log message. Exit status 0 only if every call returned
 * what it should; otherwise a message on stderr says which.
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#ifdef _WIN32
#include <fcntl.h>
#include <io.h>
#include <windows.h>
static void *load_library(const char *path) { return (void *)LoadLibraryA(path); }
static void *symbol(void *lib, const char *name) { return (void *)GetProcAddress((HMODULE)lib, name); }
#else
#include <dlfcn.h>
static void *load_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(void *lib, const char *name) { return dlsym(lib, name); }
#endif

#define STEPS 1000
#define SNAPSHOT_STEP 700
#define H 1e-3
#define MAX_VRS 256

static void die(const char *fmt, ...) {
    va_list args;
    va_start(args, fmt);
    fputs("driver: ", stderr);
    vfprintf(stderr, fmt, args);
    fputc('\n', stderr);
    va_end(args);
    exit(1);
}

/* ---- the library --------------------------------------------------------- */

static struct {
    fmi2GetTypesPlatformTYPE *getTypesPlatform;
    fmi2GetVersionTYPE *getVersion;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2GetRealTYPE *getReal;
    fmi2GetBooleanTYPE *getBoolean;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2GetFMUstateTYPE *getFMUstate;
    fmi2SetFMUstateTYPE *setFMUstate;
    fmi2FreeFMUstateTYPE *freeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *serializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *serializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *deSerializeFMUstate;
    fmi2DoStepTYPE *doStep;
} fmi;

/* fmi2Functions.h: the common and co-simulation functions. Each must be there
   (an importer may look up every one); the ones this driver calls are kept. */
static const char *const FMI2_FUNCTIONS[] = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
    "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus",
};

static void *must(void *lib, const char *name) {
    void *p = symbol(lib, name);
    if (!p) die("the library has no %s", name);
    return p;
}

static void load(const char *path) {
    void *lib = load_library(path);
    if (!lib) die("cannot load %s", path);
    for (size_t i = 0; i < sizeof FMI2_FUNCTIONS / sizeof *FMI2_FUNCTIONS; i++) must(lib, FMI2_FUNCTIONS[i]);
    fmi.getTypesPlatform = must(lib, "fmi2GetTypesPlatform");
    fmi.getVersion = must(lib, "fmi2GetVersion");
    fmi.instantiate = must(lib, "fmi2Instantiate");
    fmi.freeInstance = must(lib, "fmi2FreeInstance");
    fmi.setupExperiment = must(lib, "fmi2SetupExperiment");
    fmi.enterInitializationMode = must(lib, "fmi2EnterInitializationMode");
    fmi.exitInitializationMode = must(lib, "fmi2ExitInitializationMode");
    fmi.terminate = must(lib, "fmi2Terminate");
    fmi.getReal = must(lib, "fmi2GetReal");
    fmi.getBoolean = must(lib, "fmi2GetBoolean");
    fmi.setReal = must(lib, "fmi2SetReal");
    fmi.setInteger = must(lib, "fmi2SetInteger");
    fmi.getFMUstate = must(lib, "fmi2GetFMUstate");
    fmi.setFMUstate = must(lib, "fmi2SetFMUstate");
    fmi.freeFMUstate = must(lib, "fmi2FreeFMUstate");
    fmi.serializedFMUstateSize = must(lib, "fmi2SerializedFMUstateSize");
    fmi.serializeFMUstate = must(lib, "fmi2SerializeFMUstate");
    fmi.deSerializeFMUstate = must(lib, "fmi2DeSerializeFMUstate");
    fmi.doStep = must(lib, "fmi2DoStep");
}

static void ok(fmi2Status status, const char *call) {
    if (status != fmi2OK) die("%s returned status %d, not fmi2OK", call, (int)status);
}

/* ---- the plan (value references from the model description) -------------- */

static struct {
    char guid[128];
    fmi2ValueReference mu, gait, pitch, angles[8], refused;
    fmi2Real mu_value, refused_value;
    fmi2Integer gait_value;
    fmi2ValueReference reals[MAX_VRS], booleans[MAX_VRS];
    size_t n_reals, n_booleans;
} plan;

/* Lines "key value..." (run.py writes them): guid, mu VR VALUE, gait VR VALUE, pitch VR,
   angles VR x8, refuse VR VALUE, reals VR..., booleans VR.... */
static void read_plan(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) die("cannot open the plan %s", path);
    char key[32];
    int seen = 0;
    while (fscanf(f, "%31s", key) == 1) {
        if (!strcmp(key, "guid")) {
            if (fscanf(f, "%127s", plan.guid) != 1) die("plan: guid without a value");
        } else if (!strcmp(key, "mu")) {
            if (fscanf(f, "%u %lf", &plan.mu, &plan.mu_value) != 2) die("plan: mu needs VR VALUE");
        } else if (!strcmp(key, "gait")) {
            if (fscanf(f, "%u %d", &plan.gait, &plan.gait_value) != 2) die("plan: gait needs VR VALUE");
        } else if (!strcmp(key, "pitch")) {
            if (fscanf(f, "%u", &plan.pitch) != 1) die("plan: pitch needs VR");
        } else if (!strcmp(key, "angles")) {
            for (int j = 0; j < 8; j++)
                if (fscanf(f, "%u", &plan.angles[j]) != 1) die("plan: angles needs 8 VRs");
        } else if (!strcmp(key, "refuse")) {
            if (fscanf(f, "%u %lf", &plan.refused, &plan.refused_value) != 2) die("plan: refuse needs VR VALUE");
        } else if (!strcmp(key, "reals") || !strcmp(key, "booleans")) {
            int reals = !strcmp(key, "reals");
            fmi2ValueReference *vrs = reals ? plan.reals : plan.booleans;
            size_t *n = reals ? &plan.n_reals : &plan.n_booleans;
            while (*n < MAX_VRS && fscanf(f, "%u", &vrs[*n]) == 1) (*n)++;
        } else {
            die("plan: unknown key %s", key);
        }
        seen++;
    }
    fclose(f);
    if (seen != 8 || !plan.n_reals || !plan.n_booleans) die("plan %s is incomplete (%d keys)", path, seen);
}

/* ---- the run --------------------------------------------------------------- */

static const char *const STATUS[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};
static int errors_logged;

/* The FMU formats its own messages and passes them as "%s" and one string. */
static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    char text[2048];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    if (status == fmi2Error) errors_logged++;
    printf("log %s %s %s: %s\n", instance, (unsigned)status < 6 ? STATUS[status] : "?", category, text);
}

/* sin without libm, so that the inputs are the same bits on both platforms
   (msvcrt's and glibc's sin may differ in the last bit): range reduction by 2π
   and a Taylor series, in plain IEEE double arithmetic. */
static double sine(double x) {
    const double two_pi = 6.283185307179586;
    while (x > 3.141592653589793) x -= two_pi;
    while (x < -3.141592653589793) x += two_pi;
    double term = x, sum = x;
    for (int n = 1; n < 14; n++) {
        term *= -x * x / ((2.0 * n) * (2.0 * n + 1.0));
        sum += term;
    }
    return sum;
}

/* The measured values of tests/fmu.rs's sequence: pitch 0.05 sin 3t, angles 0.5 + 0.1 sin(2t + j). */
/* An instance of the plan's GUID, set up and initialized with the plan's mu and gait. */
static fmi2Component start(const char *name, const char *resources, const fmi2CallbackFunctions *callbacks) {
    fmi2Component c = fmi.instantiate(name, fmi2CoSimulation, plan.guid, resources, callbacks, fmi2False, fmi2False);
    if (!c) die("fmi2Instantiate(%s) returned NULL", name);
    ok(fmi.setupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
    ok(fmi.enterInitializationMode(c), "fmi2EnterInitializationMode");
    ok(fmi.setReal(c, &plan.mu, 1, &plan.mu_value), "fmi2SetReal(mu)");
    ok(fmi.setInteger(c, &plan.gait, 1, &plan.gait_value), "fmi2SetInteger(gait)");
    ok(fmi.exitInitializationMode(c), "fmi2ExitInitializationMode");
    return c;
}

static void set_measured(fmi2Component c, int k) {
    double t = k * H;
    fmi2ValueReference vrs[9];
    fmi2Real values[9];
    vrs[0] = plan.pitch;
    values[0] = 0.05 * sine(3.0 * t);
    for (int j = 0; j < 8; j++) {
        vrs[1 + j] = plan.angles[j];
        values[1 + j] = 0.5 + 0.1 * sine(2.0 * t + j);
    }
    ok(fmi.setReal(c, vrs, 9, values), "fmi2SetReal(measured)");
}

static uint64_t bits(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

/* The bytes of a file, for STATE. */
static fmi2Byte *read_file(const char *path, size_t *size) {
    FILE *f = fopen(path, "rb");
    if (!f) die("cannot open the state %s", path);
    fmi2Byte *data = malloc(1 << 16);
    if (!data) die("out of memory");
    *size = fread(data, 1, 1 << 16, f);
    if (!feof(f) || ferror(f)) die("cannot read the state %s (more than 64 kB?)", path);
    fclose(f);
    return data;
}

static fmi2Real outputs[STEPS][MAX_VRS];
static fmi2Boolean flags[STEPS][MAX_VRS];

/* Steps k = from..STEPS-1. The "first" pass records and prints its outputs ("step k ..."), the
   "foreign" pass prints them ("foreign k ..."), any other pass must repeat the record bit for bit. */
static void run(fmi2Component c, int from, const char *pass) {
    int record = !strcmp(pass, "first"), print = record || !strcmp(pass, "foreign");
    fmi2Real real[MAX_VRS];
    fmi2Boolean boolean[MAX_VRS];
    for (int k = from; k < STEPS; k++) {
        set_measured(c, k);
        ok(fmi.doStep(c, k * H, H, fmi2True), "fmi2DoStep");
        ok(fmi.getReal(c, plan.reals, plan.n_reals, real), "fmi2GetReal(outputs)");
        ok(fmi.getBoolean(c, plan.booleans, plan.n_booleans, boolean), "fmi2GetBoolean(outputs)");
        if (record) {
            memcpy(outputs[k], real, sizeof real);
            memcpy(flags[k], boolean, sizeof boolean);
        }
        if (print) {
            printf("%s %d", record ? "step" : "foreign", k);
            for (size_t i = 0; i < plan.n_reals; i++) printf(" %016" PRIx64, bits(real[i]));
            for (size_t i = 0; i < plan.n_booleans; i++) printf(" %d", boolean[i]);
            printf("\n");
            continue;
        }
        for (size_t i = 0; i < plan.n_reals; i++)
            if (bits(real[i]) != bits(outputs[k][i]))
                die("%s: step %d, output vr %u = %.17g, the first run had %.17g", pass, k, plan.reals[i], real[i],
                    outputs[k][i]);
        for (size_t i = 0; i < plan.n_booleans; i++)
            if (boolean[i] != flags[k][i]) die("%s: step %d, Boolean vr %u differs", pass, k, plan.booleans[i]);
    }
    printf("%s: steps %d-%d\n", pass, from, STEPS - 1);
}

int main(int argc, char **argv) {
    if (argc != 3 && argc != 4) die("usage: driver LIBRARY PLAN [STATE]");
#ifdef _WIN32
    _setmode(_fileno(stdout), _O_BINARY); /* "\n", not "\r\n": the transcripts compare as text */
#endif
    read_plan(argv[2]);
    load(argv[1]);
    printf("version %s platform %s\n", fmi.getVersion(), fmi.getTypesPlatform());

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    /* QuadrupedCpg has no resources and does not read the location. */
    const char *resources = "file:///resources";
    if (fmi.instantiate("foreign", fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}", resources, &callbacks,
                        fmi2False, fmi2False))
        die("fmi2Instantiate accepted a foreign GUID");
    fmi2Component c = start("win", resources, &callbacks);

    run(c, 0, "first"); /* the record; the state is taken from a second instance's identical run below */

    /* The same run again up to the snapshot, from a fresh instance, then the state. */
    fmi2Component d = start("win2", resources, &callbacks);
    for (int k = 0; k < SNAPSHOT_STEP; k++) {
        set_measured(d, k);
        ok(fmi.doStep(d, k * H, H, fmi2True), "fmi2DoStep");
    }
    fmi2FMUstate state = NULL;
    ok(fmi.getFMUstate(d, &state), "fmi2GetFMUstate");
    size_t size = 0;
    ok(fmi.serializedFMUstateSize(d, state, &size), "fmi2SerializedFMUstateSize");
    fmi2Byte *blob = malloc(size);
    if (!blob) die("out of memory");
    ok(fmi.serializeFMUstate(d, state, blob, size), "fmi2SerializeFMUstate");
    printf("state %zu ", size);
    for (size_t i = 0; i < size; i++) printf("%02x", (unsigned char)blob[i]);
    printf("\n");
    run(d, SNAPSHOT_STEP, "continued");

    /* Back to the state in memory, in the same instance (time rolls back to 0.7 s). */
    ok(fmi.setFMUstate(d, state), "fmi2SetFMUstate");
    run(d, SNAPSHOT_STEP, "restored");
    ok(fmi.freeFMUstate(d, &state), "fmi2FreeFMUstate");

    /* From the bytes, into the first instance (which has run to 1 s). */
    fmi2FMUstate copy = NULL;
    ok(fmi.deSerializeFMUstate(c, blob, size, &copy), "fmi2DeSerializeFMUstate");
    ok(fmi.setFMUstate(c, copy), "fmi2SetFMUstate(deserialized)");
    run(c, SNAPSHOT_STEP, "deserialized");
    ok(fmi.freeFMUstate(c, &copy), "fmi2FreeFMUstate");
    free(blob);

    /* The other platform's state: the serialized format is platform-independent. */
    if (argc == 4) {
        size_t foreign_size;
        fmi2Byte *foreign = read_file(argv[3], &foreign_size);
        ok(fmi.deSerializeFMUstate(c, foreign, foreign_size, &copy), "fmi2DeSerializeFMUstate(STATE)");
        ok(fmi.setFMUstate(c, copy), "fmi2SetFMUstate(STATE)");
        ok(fmi.freeFMUstate(c, &copy), "fmi2FreeFMUstate(STATE)");
        free(foreign);
        run(c, SNAPSHOT_STEP, "foreign");
    }

    /* An out-of-range value: fmi2Error, a message through the logger, the value not applied. */
    int before = errors_logged;
    fmi2Status refused = fmi.setReal(c, &plan.refused, 1, &plan.refused_value);
    if (refused != fmi2Error) die("fmi2SetReal(%.17g) returned %d, not fmi2Error", plan.refused_value, (int)refused);
    if (errors_logged != before + 1) die("the refused value logged %d errors, not 1", errors_logged - before);
    ok(fmi.doStep(c, STEPS * H, H, fmi2True), "fmi2DoStep after the refused value");
    fmi2Real first;
    ok(fmi.getReal(c, plan.reals, 1, &first), "fmi2GetReal after the refused value");
    printf("refused, then %016" PRIx64 "\n", bits(first));

    ok(fmi.terminate(c), "fmi2Terminate");
    ok(fmi.terminate(d), "fmi2Terminate");
    fmi.freeInstance(c);
    fmi.freeInstance(d);
    printf("done\n");
    return 0;
}
