/* The binary of every umpcosim FMU (binaries/linux64/<Model>.so): a guard in front of
 * pythonfmu's binary, which the build packs beside it as binaries/linux64/<Model>_pythonfmu.so.
 *
 * What a host loads and calls is this library. It
 *   1. chooses the Python the FMU runs in by one rule, never by PATH, PYTHONHOME or whichever
 *      python3 comes first (docs/hosts.md, "Which Python an FMU runs in"):
 *        a. a Python already running in the process (a Python host): that one, if its minor
 *           version is the FMU's;
 *        b. else the executable named by UMPCOSIM_FMU_PYTHON;
 *        c. else the Python that built the FMU (recorded in resources/umpcosim_guard.txt), if it
 *           is still there;
 *        d. else the libpython of the FMU's Python version that the system's dynamic loader
 *           finds, with the standard library of the installation it belongs to;
 *      and for b-d loads that Python's shared library (RTLD_GLOBAL, so that extension modules
 *      see its symbols) and starts it as that executable would start with -E: its own standard
 *      library, its own site-packages (a virtual environment's, for a venv's executable), no
 *      PYTHON* environment variable of the host;
 *   2. checks every call against the FMI 2.0 co-simulation state machine and the FMU's variable
 *      table (type, causality, variability of each value reference), refusing a host's mistake
 *      with fmi2Error and a log line at error severity that names the call and the variable,
 *      instead of passing it to pythonfmu's binary, where some crash the process;
 *   3. forwards every accepted call, and every message of pythonfmu's binary to the host's
 *      logger: warnings and errors always (pythonfmu's binary drops every message, errors
 *      included, unless the host asked for debug logging), others as the host asked; fmi2Fatal
 *      from pythonfmu (a Python exception, after which its instance is gone) becomes fmi2Error,
 *      and every later call on that instance but fmi2FreeInstance is refused.
 * It holds no Python code and calls no Python function but the few set-up functions of 1.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <glob.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <wchar.h>

#ifndef GUARD_SOURCE_DIGEST
#define GUARD_SOURCE_DIGEST "unknown"
#endif
/* the build checks that a compiled guard is made from the current source by this string */
__attribute__((visibility("default"), used)) const char umpcosim_guard_digest[] = "umpcosim-guard-digest:" GUARD_SOURCE_DIGEST;

#define EXPORT __attribute__((visibility("default")))

/* ---- FMI 2.0 types (fmi2TypesPlatform.h, fmi2FunctionTypes.h) ---- */
typedef void* fmi2Component;
typedef void* fmi2ComponentEnvironment;
typedef void* fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char* fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef void* (*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void*);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

/* ---- pythonfmu's binary: its functions, loaded once ---- */
typedef fmi2Component (*InstantiateF)(fmi2String, fmi2Type, fmi2String, fmi2String, const fmi2CallbackFunctions*,
                                      fmi2Boolean, fmi2Boolean);
typedef void (*FreeF)(fmi2Component);
typedef fmi2Status (*DebugF)(fmi2Component, fmi2Boolean, size_t, const fmi2String[]);
typedef fmi2Status (*SetupF)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
typedef fmi2Status (*PlainF)(fmi2Component);
typedef fmi2Status (*GetRealF)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
typedef fmi2Status (*GetIntF)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
typedef fmi2Status (*GetBoolF)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]);
typedef fmi2Status (*GetStrF)(fmi2Component, const fmi2ValueReference[], size_t, fmi2String[]);
typedef fmi2Status (*SetRealF)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
typedef fmi2Status (*SetIntF)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[]);
typedef fmi2Status (*SetBoolF)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Boolean[]);
typedef fmi2Status (*SetStrF)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2String[]);
typedef fmi2Status (*GetStateF)(fmi2Component, fmi2FMUstate*);
typedef fmi2Status (*SetStateF)(fmi2Component, fmi2FMUstate);
typedef fmi2Status (*FreeStateF)(fmi2Component, fmi2FMUstate*);
typedef fmi2Status (*SizeStateF)(fmi2Component, fmi2FMUstate, size_t*);
typedef fmi2Status (*SerializeF)(fmi2Component, fmi2FMUstate, fmi2Byte[], size_t);
typedef fmi2Status (*DeserializeF)(fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate*);
typedef fmi2Status (*DirDerF)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2ValueReference[], size_t,
                              const fmi2Real[], fmi2Real[]);
typedef fmi2Status (*SetInDerF)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[], const fmi2Real[]);
typedef fmi2Status (*GetOutDerF)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[], fmi2Real[]);
typedef fmi2Status (*DoStepF)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*StatusF)(fmi2Component, const fmi2StatusKind, fmi2Status*);
typedef fmi2Status (*RealStatusF)(fmi2Component, const fmi2StatusKind, fmi2Real*);
typedef fmi2Status (*IntStatusF)(fmi2Component, const fmi2StatusKind, fmi2Integer*);
typedef fmi2Status (*BoolStatusF)(fmi2Component, const fmi2StatusKind, fmi2Boolean*);
typedef fmi2Status (*StrStatusF)(fmi2Component, const fmi2StatusKind, fmi2String*);

static struct {
    void* handle;
    InstantiateF instantiate;
    FreeF freeInstance;
    DebugF setDebugLogging;
    SetupF setupExperiment;
    PlainF enterInit, exitInit, terminate, reset, cancelStep;
    GetRealF getReal;
    GetIntF getInteger;
    GetBoolF getBoolean;
    GetStrF getString;
    SetRealF setReal;
    SetIntF setInteger;
    SetBoolF setBoolean;
    SetStrF setString;
    GetStateF getState;
    SetStateF setState;
    FreeStateF freeState;
    SizeStateF sizeState;
    SerializeF serialize;
    DeserializeF deserialize;
    DirDerF directionalDerivative;
    SetInDerF setInputDerivatives;
    GetOutDerF getOutputDerivatives;
    DoStepF doStep;
    StatusF getStatus;
    RealStatusF getRealStatus;
    IntStatusF getIntegerStatus;
    BoolStatusF getBooleanStatus;
    StrStatusF getStringStatus;
} inner;

/* ---- the FMU's record (resources/umpcosim_guard.txt, written by the build) ---- */
enum { T_REAL, T_INTEGER, T_BOOLEAN, T_STRING };
static const char* TYPE_NAME[] = {"Real", "Integer", "Boolean", "String"};
enum { C_PARAMETER, C_INPUT, C_OUTPUT, C_OTHER };
enum { V_FIXED, V_TUNABLE, V_OTHER };

typedef struct {
    unsigned int vr;
    int type, causality, variability;
    char name[120];
} Variable;

static struct {
    int loaded;
    char model[64];
    char guid[80];
    char python[16];         /* "3.11" */
    char executable[PATH_MAX];
    char binary[128];        /* pythonfmu's, beside this library */
    Variable* variables;
    size_t nvariables;
    unsigned max_vr;
    const Variable** by_vr[4];   /* for each type, the variable of each value reference up to max_vr, or NULL */
} record;

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

/* ---- instances ---- */
enum { S_INSTANTIATED, S_INITIALISATION, S_STEPPING, S_TERMINATED, S_FAILED, S_FREED };
static const char* STATE_NAME[] = {"instantiated", "initialisation mode", "stepping", "terminated",
                                   "failed (fmi2Fatal from pythonfmu's binary)", "freed"};

typedef struct Guard {
    fmi2Component inner;
    fmi2CallbackFunctions host;   /* the host's callbacks */
    fmi2CallbackFunctions mine;   /* what pythonfmu's binary gets: our logger, this guard as environment */
    char name[256];
    int state;
    int logging;                  /* the host's fmi2SetDebugLogging */
    int errors;                   /* messages at error severity passed on */
    char** categories;
    size_t ncategories;
    struct Guard* next;
} Guard;

static Guard* live = NULL;
#define TOMBSTONES 32
static Guard* freed[TOMBSTONES];  /* the last instances freed: a call on one is named, not a crash */
static size_t nfreed = 0;

static void host_log(const Guard* g, fmi2Status status, const char* category, const char* fmt, ...)
    __attribute__((format(printf, 4, 5)));

/* The host's logger takes a format (FMI 2.0); hosts that print the message as it is (fmpy) are as
 * common as those that format it (the FMI Library), so the message is passed as the format with
 * every '%' doubled: text for the ones, the same text for the others, and no argument either reads. */
static void pass_on(const Guard* g, fmi2Status status, const char* category, const char* message)
{
    char escaped[4096];
    size_t j = 0;
    for (size_t i = 0; message[i] && j + 2 < sizeof escaped; i++) {
        if (message[i] == '%') escaped[j++] = '%';
        escaped[j++] = message[i];
    }
    escaped[j] = 0;
    g->host.logger(g->host.componentEnvironment, g->name, status, category, escaped);
}

static void host_log(const Guard* g, fmi2Status status, const char* category, const char* fmt, ...)
{
    if (g == NULL || g->host.logger == NULL) return;
    char message[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    pass_on(g, status, category, message);
}

static Guard* find_live(fmi2Component c)
{
    for (Guard* g = live; g; g = g->next)
        if ((fmi2Component)g == c) return g;
    return NULL;
}

static Guard* find_freed(fmi2Component c)
{
    for (size_t i = 0; i < nfreed; i++)
        if ((fmi2Component)freed[i] == c) return freed[i];
    return NULL;
}

/* The instance a call is for, or NULL after logging why the call is refused. */
static Guard* instance(fmi2Component c, const char* call)
{
    pthread_mutex_lock(&lock);
    Guard* g = find_live(c);
    Guard* f = g ? NULL : find_freed(c);
    pthread_mutex_unlock(&lock);
    if (g) {
        if (g->state == S_FAILED && strcmp(call, "fmi2FreeInstance") != 0) {
            host_log(g, fmi2Error, "logStatusError",
                     "%s refused: instance '%s' of %s.fmu failed earlier (an fmi2Fatal of pythonfmu's binary, logged "
                     "then); only fmi2FreeInstance is accepted now", call, g->name, record.model);
            return NULL;
        }
        return g;
    }
    if (f)
        host_log(f, fmi2Error, "logStatusError", "%s refused: instance '%s' of %s.fmu was freed by fmi2FreeInstance",
                 call, f->name, record.model);
    return NULL;
}

static int allowed_in(Guard* g, const char* call, unsigned mask)
{
    if (mask & (1u << g->state)) return 1;
    host_log(g, fmi2Error, "logStatusError", "%s refused: not allowed while instance '%s' is %s", call, g->name,
             STATE_NAME[g->state]);
    return 0;
}

#define IN(s) (1u << (s))
#define ANY_ALIVE (IN(S_INSTANTIATED) | IN(S_INITIALISATION) | IN(S_STEPPING) | IN(S_TERMINATED))

/* pythonfmu's fmi2Fatal (a Python exception: its instance is gone) becomes fmi2Error, and the
 * instance accepts nothing more but fmi2FreeInstance. */
static fmi2Status result(Guard* g, fmi2Status s)
{
    if (s == fmi2Fatal) {
        g->state = S_FAILED;
        return fmi2Error;
    }
    return s;
}

/* ---- the host's logger, behind pythonfmu's ---- */
static int category_on(const Guard* g, const char* category)
{
    if (g->ncategories == 0) return 1;
    for (size_t i = 0; i < g->ncategories; i++)
        if (category && strcmp(g->categories[i], category) == 0) return 1;
    return 0;
}

static const char PY_EXCEPTION[] = "Fatal py exception encountered: ";

/* pythonfmu passes its message as the format, with no arguments: it is taken as text (a '%' in it
 * would make a host that formats read arguments that are not there). */
static void guard_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                         fmi2String message, ...)
{
    (void)name;
    Guard* g = (Guard*)env;
    if (g == NULL || g->host.logger == NULL || message == NULL) return;
    if (status == fmi2Fatal) status = fmi2Error;
    if (status >= fmi2Error) g->errors++;
    if (status < fmi2Warning && !(g->logging && category_on(g, category))) return;
    if (strncmp(message, PY_EXCEPTION, sizeof PY_EXCEPTION - 1) == 0) {
        /* "Fatal py exception encountered: [where]\n<the exception's repr>": the repr alone; the
         * FMU's own set-up errors give their message as their repr */
        const char* rest = strchr(message, '\n');
        if (rest && rest[1]) message = rest + 1;
    }
    pass_on(g, status, category, message);
}

/* ---- the record ---- */
static int parse_int(const char* s, unsigned* out)
{
    char* end;
    unsigned long v = strtoul(s, &end, 10);
    if (end == s) return 0;
    *out = (unsigned)v;
    return 1;
}

static int index_of(const char* word, const char* const* words, int n)
{
    for (int i = 0; i < n; i++)
        if (strcmp(word, words[i]) == 0) return i;
    return -1;
}

/* resources/umpcosim_guard.txt: "key value" lines, and one "variable VR TYPE CAUSALITY VARIABILITY NAME" a variable */
static int read_record(const char* resources, char* why, size_t nwhy)
{
    if (record.loaded) return 1;
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/umpcosim_guard.txt", resources);
    FILE* fh = fopen(path, "r");
    if (!fh) {
        snprintf(why, nwhy, "cannot read %.1000s: the FMU is incomplete; rebuild it (python build_fmu.py)", path);
        return 0;
    }
    static const char* const types[] = {"Real", "Integer", "Boolean", "String"};
    static const char* const causalities[] = {"parameter", "input", "output"};
    static const char* const variabilities[] = {"fixed", "tunable"};
    char line[PATH_MAX + 64];
    size_t cap = 0;
    while (fgets(line, sizeof line, fh)) {
        line[strcspn(line, "\r\n")] = 0;
        char* value = strchr(line, ' ');
        if (!value) continue;
        *value++ = 0;
        if (strcmp(line, "model") == 0) snprintf(record.model, sizeof record.model, "%s", value);
        else if (strcmp(line, "guid") == 0) snprintf(record.guid, sizeof record.guid, "%s", value);
        else if (strcmp(line, "python") == 0) snprintf(record.python, sizeof record.python, "%s", value);
        else if (strcmp(line, "executable") == 0) snprintf(record.executable, sizeof record.executable, "%s", value);
        else if (strcmp(line, "binary") == 0) snprintf(record.binary, sizeof record.binary, "%s", value);
        else if (strcmp(line, "variable") == 0) {
            char type[16], causality[32], variability[32], name[120];
            unsigned vr;
            char vrs[16];
            if (sscanf(value, "%15s %15s %31s %31s %119s", vrs, type, causality, variability, name) != 5 ||
                !parse_int(vrs, &vr))
                continue;
            if (record.nvariables == cap) {
                cap = cap ? 2 * cap : 64;
                Variable* grown = realloc(record.variables, cap * sizeof *grown);
                if (!grown) break;
                record.variables = grown;
            }
            Variable* v = &record.variables[record.nvariables++];
            v->vr = vr;
            v->type = index_of(type, types, 4);
            int c = index_of(causality, causalities, 3), va = index_of(variability, variabilities, 2);
            v->causality = c < 0 ? C_OTHER : c;
            v->variability = va < 0 ? V_OTHER : va;
            snprintf(v->name, sizeof v->name, "%s", name);
        }
    }
    fclose(fh);
    if (!record.model[0] || !record.python[0] || !record.binary[0] || record.nvariables == 0) {
        snprintf(why, nwhy, "%.1000s is incomplete; rebuild the FMU (python build_fmu.py)", path);
        return 0;
    }
    for (size_t i = 0; i < record.nvariables; i++)
        if (record.variables[i].vr > record.max_vr) record.max_vr = record.variables[i].vr;
    for (int t = 0; t < 4; t++) {
        record.by_vr[t] = calloc((size_t)record.max_vr + 1, sizeof *record.by_vr[t]);
        if (!record.by_vr[t]) {
            snprintf(why, nwhy, "out of memory reading %.1000s", path);
            return 0;
        }
    }
    for (size_t i = 0; i < record.nvariables; i++)
        if (record.variables[i].type >= 0) record.by_vr[record.variables[i].type][record.variables[i].vr] = &record.variables[i];
    record.loaded = 1;
    return 1;
}

/* every get and set looks its value references up here: a table, not a search */
static const Variable* variable(unsigned vr, int type)
{
    return vr <= record.max_vr ? record.by_vr[type][vr] : NULL;
}

static const Variable* any_variable(unsigned vr)
{
    for (int t = 0; t < 4; t++)
        if (variable(vr, t)) return variable(vr, t);
    return NULL;
}

/* Every value reference of a get or set names a variable of that type, and a set one that may be
 * set now (FMI 2.0, 4.2.4 and the co-simulation state machine). */
static int check_references(Guard* g, const char* call, const fmi2ValueReference vr[], size_t nvr, const void* values,
                            int type, int setting)
{
    if (nvr == 0) return 1;
    if (vr == NULL || values == NULL) {
        host_log(g, fmi2Error, "logStatusError", "%s refused: %zu value references with a null array", call, nvr);
        return 0;
    }
    for (size_t i = 0; i < nvr; i++) {
        const Variable* v = variable(vr[i], type);
        if (v == NULL) {
            const Variable* other = any_variable(vr[i]);
            if (other)
                host_log(g, fmi2Error, "logStatusError",
                         "%s refused: value reference %u is %s, a %s variable, not a %s one", call, vr[i], other->name,
                         other->type >= 0 ? TYPE_NAME[other->type] : "?", TYPE_NAME[type]);
            else
                host_log(g, fmi2Error, "logStatusError",
                         "%s refused: value reference %u names no %s variable of %s.fmu", call, vr[i], TYPE_NAME[type],
                         record.model);
            return 0;
        }
        if (!setting) continue;
        const char* why = NULL;
        if (v->causality == C_INPUT) {
            if (g->state == S_TERMINATED) why = "the instance is terminated";
        } else if (v->causality == C_PARAMETER) {
            if (v->variability == V_FIXED && g->state != S_INSTANTIATED && g->state != S_INITIALISATION)
                why = "it is a fixed parameter, which may be set only before fmi2ExitInitializationMode";
            else if (g->state == S_TERMINATED)
                why = "the instance is terminated";
        } else {
            why = "only parameters and inputs may be set";
        }
        if (why) {
            host_log(g, fmi2Error, "logStatusError", "%s refused: %s (value reference %u): %s", call, v->name, vr[i], why);
            return 0;
        }
    }
    return 1;
}

/* ---- the Python ---- */
static int is_executable(const char* path)
{
    struct stat st;
    return path && path[0] && stat(path, &st) == 0 && S_ISREG(st.st_mode) && access(path, X_OK) == 0;
}

static void parent(char* path)
{
    char* slash = strrchr(path, '/');
    if (slash && slash != path) *slash = 0;
    else if (slash) slash[1] = 0;
}

/* The installation (base prefix) a Python executable belongs to: pyvenv.cfg's home for a virtual
 * environment's, else the folder above the real executable's. */
static void base_prefix(const char* executable, char* out, size_t nout)
{
    char dir[PATH_MAX], cfg[PATH_MAX + 16], line[PATH_MAX + 16];
    snprintf(dir, sizeof dir, "%s", executable);
    parent(dir);
    for (int up = 0; up < 2; up++) {
        snprintf(cfg, sizeof cfg, "%s/pyvenv.cfg", dir);
        FILE* fh = fopen(cfg, "r");
        if (fh) {
            while (fgets(line, sizeof line, fh)) {
                char* eq = strchr(line, '=');
                if (!eq) continue;
                *eq = 0;
                char* key = line;
                while (*key == ' ') key++;
                if (strncmp(key, "home", 4) != 0 || (key[4] != ' ' && key[4] != 0)) continue;
                char* value = eq + 1;
                while (*value == ' ') value++;
                value[strcspn(value, "\r\n")] = 0;
                char real[PATH_MAX];
                snprintf(out, nout, "%s", realpath(value, real) ? real : value);   /* the base's bin folder */
                parent(out);
                fclose(fh);
                return;
            }
            fclose(fh);
        }
        parent(dir);
    }
    char real[PATH_MAX];
    snprintf(out, nout, "%s", realpath(executable, real) ? real : executable);
    parent(out);
    parent(out);
}

static int find_libpython_of(const char* prefix, const char* soname, char* out, size_t nout)
{
    const char* patterns[] = {"%s/lib/%s", "%s/lib64/%s", "%s/lib/*/%s"};
    for (int i = 0; i < 3; i++) {
        char pattern[PATH_MAX];
        snprintf(pattern, sizeof pattern, patterns[i], prefix, soname);
        glob_t found;
        if (glob(pattern, 0, NULL, &found) == 0 && found.gl_pathc > 0) {
            snprintf(out, nout, "%s", found.gl_pathv[0]);
            globfree(&found);
            return 1;
        }
        globfree(&found);
    }
    return 0;
}

/* the installation a loaded libpython belongs to: the first folder above it with lib/pythonX.Y/os.py */
static int home_of_library(void* handle, const char* version, char* out, size_t nout)
{
    void* symbol = dlsym(handle, "Py_GetVersion");
    Dl_info info;
    if (!symbol || !dladdr(symbol, &info) || !info.dli_fname) return 0;
    char dir[PATH_MAX];
    if (!realpath(info.dli_fname, dir)) snprintf(dir, sizeof dir, "%s", info.dli_fname);
    for (int up = 0; up < 5; up++) {
        parent(dir);
        char landmark[PATH_MAX + 32];
        snprintf(landmark, sizeof landmark, "%s/lib/python%s/os.py", dir, version);
        struct stat st;
        if (stat(landmark, &st) == 0) {
            snprintf(out, nout, "%s", dir);
            return 1;
        }
    }
    return 0;
}

typedef const char* (*VersionF)(void);
typedef int (*IntVoidF)(void);
typedef void (*SetWideF)(const wchar_t*);
typedef wchar_t* (*DecodeF)(const char*, size_t*);

static int same_minor(const char* version, const char* wanted)
{
    size_t n = strlen(wanted);
    return strncmp(version, wanted, n) == 0 && (version[n] == '.' || version[n] == 0 || version[n] == ' ' ||
                                                (version[n] >= 'a' && version[n] <= 'z'));
}

static char started[PATH_MAX + 256];   /* what was started, for the debug log */
static int python_ready = 0;

/* Load or find the Python (rule of the file's comment); 0 and why if there is none. */
static int prepare_python(char* why, size_t nwhy)
{
    if (python_ready) return 1;
    char soname[64];
    snprintf(soname, sizeof soname, "libpython%s.so.1.0", record.python);
    /* a. a Python in the process already: the host's (promoted to global if it was loaded privately) */
    void* present = dlopen(soname, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD);
    IntVoidF is_initialized = (IntVoidF)dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (is_initialized && is_initialized()) {
        VersionF version = (VersionF)dlsym(RTLD_DEFAULT, "Py_GetVersion");
        const char* running = version ? version() : "?";
        if (!same_minor(running, record.python)) {
            snprintf(why, nwhy, "%s.fmu needs Python %s and this process runs Python %.20s: run it in a Python %s host, "
                     "or rebuild it with this Python (python build_fmu.py)", record.model, record.python, running,
                     record.python);
            return 0;
        }
        snprintf(started, sizeof started, "the host's Python %.*s", (int)strcspn(running, " "), running);
        python_ready = 1;
        return 1;
    }
    if (present) dlclose(present);
    /* b, c: an executable; d: the loader's libpython */
    const char* chosen = getenv("UMPCOSIM_FMU_PYTHON");
    const char* rule = "UMPCOSIM_FMU_PYTHON";
    if (chosen && chosen[0]) {
        if (!is_executable(chosen)) {
            snprintf(why, nwhy, "UMPCOSIM_FMU_PYTHON = %.1000s is not an executable file: set it to a Python %s "
                     "executable (a virtual environment's bin/python) that has the FMU's requirements, or unset it",
                     chosen, record.python);
            return 0;
        }
    } else if (is_executable(record.executable)) {
        chosen = record.executable;
        rule = "the Python that built the FMU";
    } else {
        chosen = NULL;
        rule = "the system's";
    }
    char library[PATH_MAX], home[PATH_MAX], program[PATH_MAX + 32];
    void* lib = NULL;
    if (chosen) {
        char prefix[PATH_MAX];
        base_prefix(chosen, prefix, sizeof prefix);
        if (!find_libpython_of(prefix, soname, library, sizeof library)) {
            snprintf(why, nwhy, "%.600s (%s) has no %s under %.600s/lib: a host that is not Python needs a Python built "
                     "with its shared library (--enable-shared); set UMPCOSIM_FMU_PYTHON to one",
                     chosen, rule, soname, prefix);
            return 0;
        }
        lib = dlopen(library, RTLD_NOW | RTLD_GLOBAL);
        if (!lib) {
            snprintf(why, nwhy, "cannot load %.600s of %.600s (%s): %.600s", library, chosen, rule, dlerror());
            return 0;
        }
        snprintf(program, sizeof program, "%s", chosen);
    } else {
        lib = dlopen(soname, RTLD_NOW | RTLD_GLOBAL);
        if (!lib) {
            snprintf(why, nwhy, "%s.fmu needs Python %s and finds none: no %s where the dynamic loader looks, and "
                     "the Python that built it (%.900s) is gone; set UMPCOSIM_FMU_PYTHON to a Python %s executable "
                     "that has the FMU's requirements (documentation/index.html)", record.model, record.python, soname,
                     record.executable[0] ? record.executable : "unrecorded", record.python);
            return 0;
        }
        if (!home_of_library(lib, record.python, home, sizeof home)) {
            Dl_info info;
            void* symbol = dlsym(lib, "Py_GetVersion");
            snprintf(why, nwhy, "%s.fmu found %s (%s) but no standard library of Python %s above it; set "
                     "UMPCOSIM_FMU_PYTHON to a Python %s executable", record.model, soname,
                     symbol && dladdr(symbol, &info) ? info.dli_fname : "?", record.python, record.python);
            return 0;
        }
        Dl_info info;
        dladdr(dlsym(lib, "Py_GetVersion"), &info);
        snprintf(library, sizeof library, "%s", info.dli_fname ? info.dli_fname : soname);
        snprintf(program, sizeof program, "%s/bin/python%s", home, record.python);
    }
    VersionF version = (VersionF)dlsym(lib, "Py_GetVersion");
    const char* found = version ? version() : "?";
    if (!same_minor(found, record.python)) {
        snprintf(why, nwhy, "%.900s is Python %.20s, and %s.fmu needs Python %s", library, found, record.model,
                 record.python);
        return 0;
    }
    DecodeF decode = (DecodeF)dlsym(lib, "Py_DecodeLocale");
    SetWideF set_program = (SetWideF)dlsym(lib, "Py_SetProgramName");
    int* ignore_environment = (int*)dlsym(lib, "Py_IgnoreEnvironmentFlag");
    if (!decode || !set_program || !ignore_environment) {
        snprintf(why, nwhy, "%.900s lacks the set-up functions of Python %s (Py_SetProgramName)", library, record.python);
        return 0;
    }
    wchar_t* wide = decode(program, NULL);   /* kept: Python reads it at its start */
    if (!wide) {
        snprintf(why, nwhy, "cannot decode the path %.900s", program);
        return 0;
    }
    set_program(wide);           /* its prefix, standard library and site-packages, as `program -E` has them */
    *ignore_environment = 1;     /* no PYTHONHOME, PYTHONPATH, ... of the host */
    snprintf(started, sizeof started, "Python %.*s from %.600s as %.600s (%s)", (int)strcspn(found, " "), found,
             library, program, rule);
    python_ready = 1;
    return 1;
}

#define LOAD(field, symbol)                                        \
    do {                                                           \
        *(void**)(&inner.field) = dlsym(inner.handle, symbol);     \
        if (!inner.field) missing = symbol;                        \
    } while (0)

static int load_inner(char* why, size_t nwhy)
{
    if (inner.handle) return 1;
    Dl_info self;
    if (!dladdr((void*)&load_inner, &self) || !self.dli_fname) {
        snprintf(why, nwhy, "cannot tell where %s.fmu's binary is", record.model);
        return 0;
    }
    char path[PATH_MAX + 160];
    snprintf(path, sizeof path, "%s", self.dli_fname);
    parent(path);
    size_t n = strlen(path);
    snprintf(path + n, sizeof path - n, "/%s", record.binary);
    void* handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        snprintf(why, nwhy, "cannot load pythonfmu's binary %s: %.900s", path, dlerror());
        return 0;
    }
    inner.handle = handle;
    const char* missing = NULL;
    LOAD(instantiate, "fmi2Instantiate");
    LOAD(freeInstance, "fmi2FreeInstance");
    LOAD(setDebugLogging, "fmi2SetDebugLogging");
    LOAD(setupExperiment, "fmi2SetupExperiment");
    LOAD(enterInit, "fmi2EnterInitializationMode");
    LOAD(exitInit, "fmi2ExitInitializationMode");
    LOAD(terminate, "fmi2Terminate");
    LOAD(reset, "fmi2Reset");
    LOAD(cancelStep, "fmi2CancelStep");
    LOAD(getReal, "fmi2GetReal");
    LOAD(getInteger, "fmi2GetInteger");
    LOAD(getBoolean, "fmi2GetBoolean");
    LOAD(getString, "fmi2GetString");
    LOAD(setReal, "fmi2SetReal");
    LOAD(setInteger, "fmi2SetInteger");
    LOAD(setBoolean, "fmi2SetBoolean");
    LOAD(setString, "fmi2SetString");
    LOAD(getState, "fmi2GetFMUstate");
    LOAD(setState, "fmi2SetFMUstate");
    LOAD(freeState, "fmi2FreeFMUstate");
    LOAD(sizeState, "fmi2SerializedFMUstateSize");
    LOAD(serialize, "fmi2SerializeFMUstate");
    LOAD(deserialize, "fmi2DeSerializeFMUstate");
    LOAD(directionalDerivative, "fmi2GetDirectionalDerivative");
    LOAD(setInputDerivatives, "fmi2SetRealInputDerivatives");
    LOAD(getOutputDerivatives, "fmi2GetRealOutputDerivatives");
    LOAD(doStep, "fmi2DoStep");
    LOAD(getStatus, "fmi2GetStatus");
    LOAD(getRealStatus, "fmi2GetRealStatus");
    LOAD(getIntegerStatus, "fmi2GetIntegerStatus");
    LOAD(getBooleanStatus, "fmi2GetBooleanStatus");
    LOAD(getStringStatus, "fmi2GetStringStatus");
    if (missing) {
        snprintf(why, nwhy, "pythonfmu's binary %s has no %s", path, missing);
        dlclose(handle);
        memset(&inner, 0, sizeof inner);
        return 0;
    }
    return 1;
}

/* This library is linked with -z nodelete, and pythonfmu's binary cannot be unloaded either (its
 * interpreter thread holds it): a host that unloads the FMU and calls it again (fmpy's FMU2Slave
 * after freeInstance) finds both where they were, and the interpreter is finalised at exit. */

/* resources folder from the resource location URI (file:///path, file:/path, or a plain path) */
static void resources_folder(const char* location, char* out, size_t nout)
{
    const char* p = location;
    if (strncmp(p, "file://", 7) == 0) {
        p += 7;
        if (strncmp(p, "localhost/", 10) == 0) p += 9;
    } else if (strncmp(p, "file:", 5) == 0) {
        p += 5;
    }
    size_t j = 0;
    for (size_t i = 0; p[i] && j + 1 < nout; i++) {
        if (p[i] == '%' && p[i + 1] && p[i + 2]) {
            char hex[3] = {p[i + 1], p[i + 2], 0};
            char* end;
            long c = strtol(hex, &end, 16);
            if (*end == 0) {
                out[j++] = (char)c;
                i += 2;
                continue;
            }
        }
        out[j++] = p[i];
    }
    out[j] = 0;
    while (j > 1 && out[j - 1] == '/') out[--j] = 0;
}

/* ======================================================================================= */
EXPORT const char* fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char* fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                     fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                                     fmi2Boolean visible, fmi2Boolean loggingOn)
{
    if (functions == NULL || functions->logger == NULL) return NULL;   /* FMI 2.0: both are required */
    Guard* g = calloc(1, sizeof *g);
    if (!g) return NULL;
    g->host = *functions;
    snprintf(g->name, sizeof g->name, "%s", instanceName ? instanceName : "");
    g->logging = loggingOn == fmi2True;
    g->state = S_INSTANTIATED;
    char why[2048] = "";
    int ok = 1;
    if (instanceName == NULL || instanceName[0] == 0) {
        snprintf(why, sizeof why, "fmi2Instantiate refused: the instance name is empty");
        ok = 0;
    } else if (fmuType != fmi2CoSimulation) {
        snprintf(why, sizeof why, "fmi2Instantiate refused: this FMU is for co-simulation only (fmuType %d)", fmuType);
        ok = 0;
    } else if (fmuResourceLocation == NULL) {
        snprintf(why, sizeof why, "fmi2Instantiate refused: no resource location");
        ok = 0;
    }
    char resources[PATH_MAX];
    if (ok) {
        resources_folder(fmuResourceLocation, resources, sizeof resources);
        pthread_mutex_lock(&lock);
        ok = read_record(resources, why, sizeof why);
        if (ok && fmuGUID && record.guid[0] && strcmp(fmuGUID, record.guid) != 0) {
            snprintf(why, sizeof why, "fmi2Instantiate refused: GUID %.100s is not %s.fmu's (%s)", fmuGUID,
                     record.model, record.guid);
            ok = 0;
        }
        if (ok) ok = prepare_python(why, sizeof why) && load_inner(why, sizeof why);
        pthread_mutex_unlock(&lock);
    }
    if (!ok) {
        host_log(g, fmi2Error, "logStatusError", "%s", why);
        free(g);
        return NULL;
    }
    g->mine.logger = guard_logger;
    g->mine.allocateMemory = functions->allocateMemory ? functions->allocateMemory : calloc;
    g->mine.freeMemory = functions->freeMemory ? functions->freeMemory : free;
    g->mine.stepFinished = NULL;
    g->mine.componentEnvironment = g;
    if (g->logging) host_log(g, fmi2OK, "logAll", "%s.fmu runs in %s", record.model, started);
    /* debug logging on in pythonfmu's binary, always: the guard decides what reaches the host */
    g->inner = inner.instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, &g->mine, visible, fmi2True);
    if (g->inner == NULL) {
        if (g->errors == 0) host_log(g, fmi2Error, "logStatusError", "fmi2Instantiate of %s.fmu failed", record.model);
        free(g);
        return NULL;
    }
    pthread_mutex_lock(&lock);
    g->next = live;
    live = g;
    pthread_mutex_unlock(&lock);
    return g;
}

static void free_categories(Guard* g)
{
    for (size_t i = 0; i < g->ncategories; i++) free(g->categories[i]);
    free(g->categories);
    g->categories = NULL;
    g->ncategories = 0;
}

EXPORT void fmi2FreeInstance(fmi2Component c)
{
    Guard* g = instance(c, "fmi2FreeInstance");
    if (!g) return;
    pthread_mutex_lock(&lock);
    Guard** p = &live;
    while (*p && *p != g) p = &(*p)->next;
    if (*p) *p = g->next;
    pthread_mutex_unlock(&lock);
    /* pythonfmu's binary released the Python objects of an instance that failed without forgetting
     * them, and would release them again: such an instance's C++ shell is left, a few hundred bytes */
    if (g->state != S_FAILED) inner.freeInstance(g->inner);
    g->inner = NULL;
    g->state = S_FREED;
    free_categories(g);
    pthread_mutex_lock(&lock);
    if (nfreed == TOMBSTONES) {
        free(freed[0]);
        memmove(freed, freed + 1, (TOMBSTONES - 1) * sizeof *freed);
        nfreed--;
    }
    freed[nfreed++] = g;
    pthread_mutex_unlock(&lock);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                                      const fmi2String categories[])
{
    Guard* g = instance(c, "fmi2SetDebugLogging");
    if (!g) return fmi2Error;
    if (nCategories > 0 && categories == NULL) {
        host_log(g, fmi2Error, "logStatusError", "fmi2SetDebugLogging refused: %zu categories in a null array",
                 nCategories);
        return fmi2Error;
    }
    free_categories(g);
    g->logging = loggingOn == fmi2True;
    if (nCategories > 0) {
        g->categories = calloc(nCategories, sizeof *g->categories);
        for (size_t i = 0; g->categories && i < nCategories; i++) {
            g->categories[i] = strdup(categories[i] ? categories[i] : "");
            g->ncategories++;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                      fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Guard* g = instance(c, "fmi2SetupExperiment");
    if (!g || !allowed_in(g, "fmi2SetupExperiment", IN(S_INSTANTIATED))) return fmi2Error;
    if (!isfinite(startTime) || (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime)) ||
        (toleranceDefined && !(isfinite(tolerance) && tolerance > 0))) {
        host_log(g, fmi2Error, "logStatusError",
                 "fmi2SetupExperiment refused: startTime %g, stopTime %g (%s), tolerance %g (%s): the times must be "
                 "finite with stopTime >= startTime, the tolerance finite and > 0", startTime, stopTime,
                 stopTimeDefined ? "defined" : "undefined", tolerance, toleranceDefined ? "defined" : "undefined");
        return fmi2Error;
    }
    return result(g, inner.setupExperiment(g->inner, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime));
}

/* A call that moves the instance from one of the states `from` to `to`, if pythonfmu's binary accepts it. */
static fmi2Status transition(fmi2Component c, const char* call, unsigned from, PlainF f, int to)
{
    Guard* g = instance(c, call);
    if (!g || !allowed_in(g, call, from)) return fmi2Error;
    fmi2Status s = result(g, f(g->inner));
    if (s <= fmi2Warning && g->state != S_FAILED) g->state = to;
    return s;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    return transition(c, "fmi2EnterInitializationMode", IN(S_INSTANTIATED), inner.enterInit, S_INITIALISATION);
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    return transition(c, "fmi2ExitInitializationMode", IN(S_INITIALISATION), inner.exitInit, S_STEPPING);
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c)
{
    return transition(c, "fmi2Terminate", IN(S_INITIALISATION) | IN(S_STEPPING), inner.terminate, S_TERMINATED);
}

EXPORT fmi2Status fmi2Reset(fmi2Component c)
{
    return transition(c, "fmi2Reset", ANY_ALIVE, inner.reset, S_INSTANTIATED);
}

#define GET(fn, field, T, type)                                                                           \
    EXPORT fmi2Status fn(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, T value[])          \
    {                                                                                                     \
        Guard* g = instance(c, #fn);                                                                      \
        if (!g || !allowed_in(g, #fn, ANY_ALIVE) || !check_references(g, #fn, vr, nvr, value, type, 0))   \
            return fmi2Error;                                                                             \
        return nvr == 0 ? fmi2OK : result(g, inner.field(g->inner, vr, nvr, value));                      \
    }
GET(fmi2GetReal, getReal, fmi2Real, T_REAL)
GET(fmi2GetInteger, getInteger, fmi2Integer, T_INTEGER)
GET(fmi2GetBoolean, getBoolean, fmi2Boolean, T_BOOLEAN)
GET(fmi2GetString, getString, fmi2String, T_STRING)

#define SET(fn, field, T, type)                                                                           \
    EXPORT fmi2Status fn(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const T value[])    \
    {                                                                                                     \
        Guard* g = instance(c, #fn);                                                                      \
        if (!g || !allowed_in(g, #fn, IN(S_INSTANTIATED) | IN(S_INITIALISATION) | IN(S_STEPPING)) ||      \
            !check_references(g, #fn, vr, nvr, value, type, 1))                                           \
            return fmi2Error;                                                                             \
        return nvr == 0 ? fmi2OK : result(g, inner.field(g->inner, vr, nvr, value));                      \
    }
SET(fmi2SetReal, setReal, fmi2Real, T_REAL)
SET(fmi2SetInteger, setInteger, fmi2Integer, T_INTEGER)
SET(fmi2SetBoolean, setBoolean, fmi2Boolean, T_BOOLEAN)

EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    Guard* g = instance(c, "fmi2SetString");
    if (!g || !allowed_in(g, "fmi2SetString", IN(S_INSTANTIATED) | IN(S_INITIALISATION) | IN(S_STEPPING)) ||
        !check_references(g, "fmi2SetString", vr, nvr, value, T_STRING, 1))
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (value[i] == NULL) {
            host_log(g, fmi2Error, "logStatusError", "fmi2SetString refused: a null string for value reference %u",
                     vr[i]);
            return fmi2Error;
        }
    return nvr == 0 ? fmi2OK : result(g, inner.setString(g->inner, vr, nvr, value));
}

/* The instance of a call allowed in any state but freed or failed, whose pointer arguments are
 * there (given), or NULL after logging why it is refused (missing: what is null). */
static Guard* ready(fmi2Component c, const char* call, int given, const char* missing)
{
    Guard* g = instance(c, call);
    if (!g || !allowed_in(g, call, ANY_ALIVE)) return NULL;
    if (!given) {
        host_log(g, fmi2Error, "logStatusError", "%s refused: %s", call, missing);
        return NULL;
    }
    return g;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* state)
{
    Guard* g = ready(c, "fmi2GetFMUstate", state != NULL, "a null state pointer");
    return g ? result(g, inner.getState(g->inner, state)) : fmi2Error;
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    Guard* g = ready(c, "fmi2SetFMUstate", state != NULL, "a null state");
    return g ? result(g, inner.setState(g->inner, state)) : fmi2Error;
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* state)
{
    Guard* g = ready(c, "fmi2FreeFMUstate", 1, "");
    if (!g) return fmi2Error;
    if (!state || !*state) return fmi2OK;   /* FMI 2.0: freeing nothing is a no-op */
    return result(g, inner.freeState(g->inner, state));
}

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t* size)
{
    Guard* g = ready(c, "fmi2SerializedFMUstateSize", state && size, "a null state or size pointer");
    return g ? result(g, inner.sizeState(g->inner, state, size)) : fmi2Error;
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    Guard* g = ready(c, "fmi2SerializeFMUstate", state && (bytes || !size), "a null state or buffer");
    return g ? result(g, inner.serialize(g->inner, state, bytes, size)) : fmi2Error;
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate* state)
{
    Guard* g = ready(c, "fmi2DeSerializeFMUstate", state && (bytes || !size), "a null buffer or state pointer");
    return g ? result(g, inner.deserialize(g->inner, bytes, size, state)) : fmi2Error;
}

/* A capability the FMU does not declare: always refused, naming the call and why. */
static fmi2Status not_provided(fmi2Component c, const char* call, const char* why)
{
    Guard* g = instance(c, call);
    if (g) host_log(g, fmi2Error, "logStatusError", "%s refused: %s.fmu %s", call, record.model, why);
    return fmi2Error;
}

EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                               const fmi2ValueReference vKnown[], size_t nKnown,
                                               const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return not_provided(c, "fmi2GetDirectionalDerivative",
                        "does not provide directional derivatives (providesDirectionalDerivative is not declared)");
}

EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                              const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_provided(c, "fmi2SetRealInputDerivatives",
                        "does not interpolate inputs (canInterpolateInputs is not declared)");
}

EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                               const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_provided(c, "fmi2GetRealOutputDerivatives",
                        "gives no output derivatives (maxOutputDerivativeOrder is 0)");
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                             fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Guard* g = instance(c, "fmi2DoStep");
    if (!g || !allowed_in(g, "fmi2DoStep", IN(S_STEPPING))) return fmi2Error;
    if (!isfinite(currentCommunicationPoint) || !isfinite(communicationStepSize) || !(communicationStepSize > 0)) {
        host_log(g, fmi2Error, "logStatusError",
                 "fmi2DoStep refused: communicationStepSize = %g at currentCommunicationPoint = %g; the step size "
                 "must be finite and > 0, the time finite", communicationStepSize, currentCommunicationPoint);
        return fmi2Error;
    }
    return result(g, inner.doStep(g->inner, currentCommunicationPoint, communicationStepSize,
                                  noSetFMUStatePriorToCurrentPoint));
}

EXPORT fmi2Status fmi2CancelStep(fmi2Component c)
{
    return not_provided(c, "fmi2CancelStep", "steps synchronously (no step is pending)");
}

#define STATUS(fn, field, T)                                                 \
    EXPORT fmi2Status fn(fmi2Component c, const fmi2StatusKind s, T* value) \
    {                                                                        \
        Guard* g = ready(c, #fn, value != NULL, "a null value pointer");     \
        return g ? result(g, inner.field(g->inner, s, value)) : fmi2Error;   \
    }
STATUS(fmi2GetStatus, getStatus, fmi2Status)
STATUS(fmi2GetRealStatus, getRealStatus, fmi2Real)
STATUS(fmi2GetIntegerStatus, getIntegerStatus, fmi2Integer)
STATUS(fmi2GetBooleanStatus, getBooleanStatus, fmi2Boolean)
STATUS(fmi2GetStringStatus, getStringStatus, fmi2String)
