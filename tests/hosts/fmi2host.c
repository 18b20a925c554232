/* A minimal FMI 2.0 co-simulation host in C: no Python anywhere in it.
 *
 *     fmi2host PLAN OUT.csv
 *
 * PLAN is a text file, one directive per line ('#' starts a comment):
 *
 *     stop SECONDS                     end time (from 0)
 *     step SECONDS                     fixed macro step
 *     unit NAME DIR IDENTIFIER GUID    an FMU extracted in DIR (binaries/linux64/IDENTIFIER.so)
 *     real|int|bool UNIT VR VALUE      a start value, set before initialisation
 *     connect UNIT VR UNIT VR          a Real output to a Real input
 *     output UNIT VR                   a Real variable written to OUT.csv
 *
 * Algorithm (Jacobi): instantiate every unit, setupExperiment(0, stop), start values,
 * enterInitializationMode; three rounds of "read every connected output, then set every
 * input"; exitInitializationMode; one more exchange; a row at t = 0. Then per step: every
 * unit does doStep(t, h), then every connected output is read, then every input is set, and
 * a row is written. Values are written with 17 significant digits (exact doubles).
 * Exit status: 0 on success, 1 on a usage or load problem, 2 when an FMI call fails.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#define MAX_UNITS 16
#define MAX_ITEMS 4096

typedef struct {
    char name[256], dir[4096], identifier[256], guid[256];
    void *lib;
    fmi2Component c;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2GetRealTYPE *getReal;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetBooleanTYPE *setBoolean;
    fmi2DoStepTYPE *doStep;
} Unit;

typedef struct { int unit; fmi2ValueReference vr; char type; double value; } Start;
typedef struct { int from, to; fmi2ValueReference from_vr, to_vr; double value; } Connection;
typedef struct { int unit; fmi2ValueReference vr; } Output;

static Unit units[MAX_UNITS];
static Start starts[MAX_ITEMS];
static Connection connections[MAX_ITEMS];
static Output outputs[MAX_ITEMS];
static int n_units, n_starts, n_connections, n_outputs;

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env; (void)category;
    if (status != fmi2OK || getenv("FMI2HOST_VERBOSE")) fprintf(stderr, "[%d] %s: %s\n", (int)status, instance ? instance : "", message ? message : "");
}

static void die(int code, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    exit(code);
}

static void check(fmi2Status s, const Unit *u, const char *call) {
    if (s > fmi2Warning) die(2, "%s: %s returned status %d", u->name, call, (int)s);
}

static int unit_index(const char *name) {
    for (int i = 0; i < n_units; i++)
        if (strcmp(units[i].name, name) == 0) return i;
    die(1, "unknown unit %s", name);
    return -1;
}

static void *symbol(Unit *u, const char *name) {
    void *f = dlsym(u->lib, name);
    if (!f) die(1, "%s: no symbol %s", u->name, name);
    return f;
}

static void load(Unit *u) {
    char path[8192];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", u->dir, u->identifier);
    u->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!u->lib) die(1, "dlopen %s: %s", path, dlerror());
    u->instantiate = symbol(u, "fmi2Instantiate");
    u->freeInstance = symbol(u, "fmi2FreeInstance");
    u->setupExperiment = symbol(u, "fmi2SetupExperiment");
    u->enterInitializationMode = symbol(u, "fmi2EnterInitializationMode");
    u->exitInitializationMode = symbol(u, "fmi2ExitInitializationMode");
    u->terminate = symbol(u, "fmi2Terminate");
    u->getReal = symbol(u, "fmi2GetReal");
    u->setReal = symbol(u, "fmi2SetReal");
    u->setInteger = symbol(u, "fmi2SetInteger");
    u->setBoolean = symbol(u, "fmi2SetBoolean");
    u->doStep = symbol(u, "fmi2DoStep");
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static void exchange(void) {
    for (int i = 0; i < n_connections; i++) {
        Connection *k = &connections[i];
        check(units[k->from].getReal(units[k->from].c, &k->from_vr, 1, &k->value), &units[k->from], "fmi2GetReal");
    }
    for (int i = 0; i < n_connections; i++) {
        Connection *k = &connections[i];
        check(units[k->to].setReal(units[k->to].c, &k->to_vr, 1, &k->value), &units[k->to], "fmi2SetReal");
    }
}

static void row(FILE *out, double t) {
    fprintf(out, "%.17g", t);
    for (int i = 0; i < n_outputs; i++) {
        double v;
        Unit *u = &units[outputs[i].unit];
        check(u->getReal(u->c, &outputs[i].vr, 1, &v), u, "fmi2GetReal");
        fprintf(out, ",%.17g", v);
    }
    fputc('\n', out);
}

int main(int argc, char **argv) {
    if (argc != 3) die(1, "usage: %s PLAN OUT.csv", argv[0]);
    FILE *plan = fopen(argv[1], "r");
    if (!plan) die(1, "cannot open %s", argv[1]);
    double stop = -1.0, step = -1.0;
    char line[16384];
    while (fgets(line, sizeof line, plan)) {
        char word[32], a[4096], b[4096], c[256], d[256];
        double x;
        unsigned vr, vr2;
        if (line[0] == '#' || sscanf(line, "%31s", word) != 1) continue;
        if (strcmp(word, "stop") == 0 && sscanf(line, "%*s %lf", &stop) == 1) continue;
        if (strcmp(word, "step") == 0 && sscanf(line, "%*s %lf", &step) == 1) continue;
        if (strcmp(word, "unit") == 0 && sscanf(line, "%*s %255s %4095s %255s %255s", c, a, b, d) == 4) {
            if (n_units == MAX_UNITS) die(1, "too many units");
            Unit *u = &units[n_units++];
            snprintf(u->name, sizeof u->name, "%s", c);
            snprintf(u->dir, sizeof u->dir, "%s", a);
            snprintf(u->identifier, sizeof u->identifier, "%.255s", b);
            snprintf(u->guid, sizeof u->guid, "%s", d);
            continue;
        }
        if ((strcmp(word, "real") == 0 || strcmp(word, "int") == 0 || strcmp(word, "bool") == 0) &&
            sscanf(line, "%*s %255s %u %lf", c, &vr, &x) == 3 && n_starts < MAX_ITEMS) {
            starts[n_starts++] = (Start){unit_index(c), vr, word[0], x};
            continue;
        }
        if (strcmp(word, "connect") == 0 && sscanf(line, "%*s %255s %u %255s %u", c, &vr, d, &vr2) == 4 &&
            n_connections < MAX_ITEMS) {
            connections[n_connections++] = (Connection){unit_index(c), unit_index(d), vr, vr2, 0.0};
            continue;
        }
        if (strcmp(word, "output") == 0 && sscanf(line, "%*s %255s %u", c, &vr) == 2 && n_outputs < MAX_ITEMS) {
            outputs[n_outputs++] = (Output){unit_index(c), vr};
            continue;
        }
        die(1, "bad plan line: %s", line);
    }
    fclose(plan);
    if (!(stop > 0.0 && step > 0.0) || n_units == 0) die(1, "the plan needs stop, step and a unit");

    for (int i = 0; i < n_units; i++) {
        Unit *u = &units[i];
        char uri[8192];
        load(u);
        snprintf(uri, sizeof uri, "file://%s/resources", u->dir);
        u->c = u->instantiate(u->name, fmi2CoSimulation, u->guid, uri, &callbacks, fmi2False,
                              getenv("FMI2HOST_VERBOSE") ? fmi2True : fmi2False);   /* debug logging */
        if (!u->c) die(2, "%s: fmi2Instantiate failed", u->name);
        check(u->setupExperiment(u->c, fmi2False, 0.0, 0.0, fmi2True, stop), u, "fmi2SetupExperiment");
    }
    for (int i = 0; i < n_starts; i++) {
        Start *s = &starts[i];
        Unit *u = &units[s->unit];
        if (s->type == 'r') {
            check(u->setReal(u->c, &s->vr, 1, &s->value), u, "fmi2SetReal");
        } else if (s->type == 'i') {
            fmi2Integer v = (fmi2Integer)s->value;
            check(u->setInteger(u->c, &s->vr, 1, &v), u, "fmi2SetInteger");
        } else {
            fmi2Boolean v = s->value != 0.0;
            check(u->setBoolean(u->c, &s->vr, 1, &v), u, "fmi2SetBoolean");
        }
    }
    for (int i = 0; i < n_units; i++) check(units[i].enterInitializationMode(units[i].c), &units[i], "fmi2EnterInitializationMode");
    for (int round = 0; round < 3; round++) exchange();
    for (int i = 0; i < n_units; i++) check(units[i].exitInitializationMode(units[i].c), &units[i], "fmi2ExitInitializationMode");
    exchange();

    FILE *out = fopen(argv[2], "w");
    if (!out) die(1, "cannot write %s", argv[2]);
    long n_steps = (long)(stop / step + 0.5);
    row(out, 0.0);
    for (long k = 0; k < n_steps; k++) {
        double t = k * step;
        for (int i = 0; i < n_units; i++) check(units[i].doStep(units[i].c, t, step, fmi2True), &units[i], "fmi2DoStep");
        exchange();
        row(out, (k + 1) * step);
    }
    fclose(out);
    for (int i = 0; i < n_units; i++) {
        check(units[i].terminate(units[i].c), &units[i], "fmi2Terminate");
        units[i].freeInstance(units[i].c);
    }
    if (!getenv("FMI2HOST_KEEP_LOADED"))
        for (int i = n_units - 1; i >= 0; i--) dlclose(units[i].lib);
    return 0;
}
