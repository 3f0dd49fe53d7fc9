/* One-pass scanner of Android sensor logs: the compiled fast path of w2m_core.recordings._android.
 *
 * scan(data, names, n_values, quaternion) reads the whole log in one pass over its bytes and returns,
 * for a well-formed file, everything read_android_log needs; for anything unusual it returns None and
 * the vectorised numpy/Arrow reader (which locates and names every error) reads the file instead. So
 * this scanner never decides that a file is bad: it only accepts files it can read exactly as that
 * reader would, bit for bit.
 *
 * Lines end at a newline (a carriage return before it is dropped); other control bytes are ordinary
 * bytes of their fields, as in the vectorised reader. It accepts a file when
 *   - every line that is neither empty nor starts with '#' has a tab;
 *   - the line of a read type (the first len(n_values) names) has at least n_values[k] values;
 *   - its timestamp and values match  -?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?  and are finite;
 *   - each read type's timestamps never decrease.
 * Numbers are converted exactly (correctly rounded, as Arrow's cast does): by Clinger's fast path
 * (an integer mantissa up to 2^53 divided or multiplied by an exact power of ten up to 1e22, one IEEE
 * operation) and otherwise by strtod.
 *
 * Returns (n_lines, n_blank, header_spans, counts, unknown_spans, tables) with
 *   header_spans  : bytes, int64 pairs (start, end) of the '#' lines, in file order;
 *   counts        : tuple of int, data lines per name of `names`;
 *   unknown_spans : bytes, int64 pairs (start, end) of the type fields not in `names`;
 *   tables        : per read type, (t_s, values): bytes of float64, the times in seconds (unix_ms /
 *                   1000) and the rows of values; for the type `quaternion`, the rotation vector as
 *                   unit quaternions (x, y, z, w), four per row.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <locale.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define MAX_NAMES 64
#define MAX_READ 16
#define MAX_VALUES 16

typedef struct {
    char *data;
    size_t used, cap;
} Growable;

static int grow(Growable *g, size_t n) {
    size_t cap = g->cap ? g->cap : 4096;
    while (cap < g->used + n) cap *= 2;
    char *p = realloc(g->data, cap);
    if (!p) return -1;
    g->data = p;
    g->cap = cap;
    return 0;
}

static int grow_push(Growable *g, const void *src, size_t n) {
    if (g->used + n > g->cap && grow(g, n)) return -1;
    memcpy(g->data + g->used, src, n);
    g->used += n;
    return 0;
}

static const uint64_t POW10_INT[9] = {1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000};

static const double POW10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/* The value of eight ASCII digits (a little-endian word), as in Lemire's fast_float. */
static inline uint64_t digits8(uint64_t w) {
    const uint64_t mask = UINT64_C(0x000000FF000000FF);
    const uint64_t mul1 = UINT64_C(0x000F424000000064); /* 100 + (1000000 << 32) */
    const uint64_t mul2 = UINT64_C(0x0000271000000001); /* 1 + (10000 << 32) */
    w -= UINT64_C(0x3030303030303030);
    w = (w * 10) + (w >> 8);
    return (((w & mask) * mul1) + (((w >> 16) & mask) * mul2)) >> 32;
}

/* Read digits from *pp (up to end) into *m while they fit 19 significant ones, one byte at a time (the
 * general parser's rare cases); returns the number of digits read (all of them, also those past 19)
 * and counts the ones kept in *kept. */
static int read_digits(const char **pp, const char *end, uint64_t *m, int n_digits, int *kept) {
    const char *p = *pp;
    int n = 0;
    *kept = 0;
    for (; p < end && (unsigned)(*p - '0') < 10; ++p, ++n) {
        if (n_digits + n < 19) {
            *m = *m * 10 + (uint64_t)(*p - '0');
            ++*kept;
        }
    }
    *pp = p;
    return n;
}

/* The number of digits that lead the word w (bytes in memory order), 0..8. A byte is a digit when
 * its high nibble is 3 and adding 6 keeps it so; a carry out of a non-digit byte can only disturb the
 * bytes after it, not the position of the first non-digit. */
static inline int digit_run8(uint64_t w) {
    const uint64_t highs = UINT64_C(0xF0F0F0F0F0F0F0F0), threes = UINT64_C(0x3030303030303030);
    uint64_t non_digit = ((w & highs) ^ threes) | (((w + UINT64_C(0x0606060606060606)) & highs) ^ threes);
    return non_digit ? __builtin_ctzll(non_digit) >> 3 : 8;
}

/* The value of the first n (1..8) digits of w. */
static inline uint64_t leading_digits(uint64_t w, int n) {
    int shift = 8 * (8 - n);
    if (shift) w = (w << shift) | (UINT64_C(0x3030303030303030) >> (64 - shift));
    return digits8(w);
}

/* Append the digits at *pp to *m, eight bytes at a time, while the number has at most 19 digits (*n
 * counts them). Returns the digits read, or -1 when the general parser must decide (more digits, or
 * an 8-byte load that would pass limit, the buffer's end); *pp then points past the digits, at a byte
 * inside the buffer. */
static inline int digit_chunks(const char **pp, const char *limit, uint64_t *m, int *n) {
    const char *p = *pp;
    int read = 0, run;
    uint64_t w;
    do {
        if (limit - p < 8) return -1;
        memcpy(&w, p, 8);
        run = digit_run8(w);
        if (!run) break;
        if (*n + run > 19) return -1;
        *m = *m * POW10_INT[run] + leading_digits(w, run);
        p += run;
        *n += run;
        read += run;
    } while (run == 8);
    *pp = p;
    return read;
}

/* The common case of parse_number, with few data-dependent branches: -?d+.d+ or -?d+ with at most
 * 19 digits, every 8-byte load inside the buffer (which ends at limit). Returns where the number
 * ends, or NULL when the general parser must decide. */
static inline const char *parse_plain(const char *p, const char *limit, double *out) {
    if (limit - p < 9) return NULL;
    int neg = *p == '-';
    p += neg;
    uint64_t m = 0;
    int n = 0, frac = 0;
    if (digit_chunks(&p, limit, &m, &n) <= 0) return NULL;
    if (*p == '.') {
        ++p;
        frac = digit_chunks(&p, limit, &m, &n);
        if (frac <= 0) return NULL;
    }
    if (*p == 'e' || *p == 'E' || m > (UINT64_C(1) << 53)) return NULL;
    double v = (double)m / POW10[frac]; /* exact operands (frac <= 19), one rounding */
    uint64_t bits;
    memcpy(&bits, &v, 8);
    bits ^= (uint64_t)neg << 63; /* the sign without a branch */
    memcpy(out, &bits, 8);
    return p;
}

/* Parse the number that starts at p and ends at a tab or at end (the line's end). Returns where it
 * ends and sets *out, or NULL when the field is not in the accepted grammar or not finite. */
static const char *parse_number(const char *p, const char *end, const char *limit, double *out) {
    const char *fast = parse_plain(p, limit, out);
    if (fast && fast <= end && (fast == end || *fast == '\t')) return fast;
    const char *s = p;
    int neg = 0;
    if (p < end && *p == '-') {
        neg = 1;
        ++p;
    }
    uint64_t m = 0;
    int kept = 0, frac = 0;
    int n_digits = read_digits(&p, end, &m, 0, &kept);
    if (n_digits == 0) return NULL;
    if (p < end && *p == '.') {
        ++p;
        int n_frac = read_digits(&p, end, &m, n_digits, &frac);
        if (n_frac == 0) return NULL;
        n_digits += n_frac;
    }
    long e = 0;
    if (p < end && (*p == 'e' || *p == 'E')) {
        ++p;
        int eneg = 0;
        if (p < end && (*p == '-' || *p == '+')) {
            eneg = *p == '-';
            ++p;
        }
        const char *e0 = p;
        while (p < end && (unsigned)(*p - '0') < 10) {
            if (e < 100000) e = e * 10 + (*p - '0');
            ++p;
        }
        if (p == e0) return NULL;
        if (eneg) e = -e;
    }
    if (p < end && *p != '\t') return NULL;
    long e10 = e - frac;
    if (n_digits <= 19 && m <= (UINT64_C(1) << 53) && e10 >= -22 && e10 <= 22) {
        double v = (double)m; /* exact, and so is the power of ten: one rounding, always finite */
        v = e10 < 0 ? v / POW10[-e10] : v * POW10[e10];
        *out = neg ? -v : v;
        return p;
    }
    char tmp[128];
    size_t n = (size_t)(p - s);
    if (n >= sizeof tmp) return NULL;
    memcpy(tmp, s, n);
    tmp[n] = '\0';
    char *stop;
    double v = strtod(tmp, &stop);
    if (stop != tmp + n || !isfinite(v)) return NULL;
    *out = neg && v == 0.0 ? -0.0 : v;
    return p;
}

typedef struct {
    const char *name;
    Py_ssize_t len;
} Name;

/* The end of the field that starts at p: the next tab, or the end of the line. */
static const char *field_end(const char *p, const char *le) {
    const char *t = memchr(p, '\t', (size_t)(le - p));
    return t ? t : le;
}

/* Android rotation-vector values (x, y, z per row) to unit quaternions (x, y, z, w), with the
 * operations, and their order, of _rotation_vector_to_quaternion in _android.py (so, without
 * fused multiply-adds, the same bits): w = sqrt(max(1 - |xyz|^2, 0)), then q / |q| (q where |q| = 0). */
static void to_quaternions(const double *v, size_t n, double *q) {
    for (size_t i = 0; i < n; ++i, v += 3, q += 4) {
        double x = v[0], y = v[1], z = v[2];
        double xyz2 = x * x + y * y + z * z;
        double one_minus = 1.0 - xyz2;
        double w = sqrt(one_minus > 0.0 ? one_minus : 0.0);
        double norm = sqrt(xyz2 + w * w);
        if (!(norm > 0.0)) norm = 1.0;
        q[0] = x / norm;
        q[1] = y / norm;
        q[2] = z / norm;
        q[3] = w / norm;
    }
}

/* The scan itself, without the GIL. Returns 0 (accepted), 1 (declined), -1 (out of memory). Per read
 * type k, times[k] gets the timestamps in milliseconds and values[k] the rows of n_values[k] values. */
static int scan_bytes(const char *buf, Py_ssize_t n, const Name *names, int n_names, const int *n_values,
                      int n_read, Py_ssize_t *n_lines, Py_ssize_t *n_blank, Growable *headers,
                      Py_ssize_t *counts, Growable *unknown, Growable *times, Growable *values) {
    const char *p = buf, *end = buf + n;
    *n_lines = 0;
    *n_blank = 0;
    int last_code = 0;
    while (p < end) {
        const char *ls = p;
        const char *le = memchr(p, '\n', (size_t)(end - p));
        if (!le) le = end;
        p = le < end ? le + 1 : end;
        ++*n_lines;
        if (le > ls && le[-1] == '\r') --le; /* a carriage return ending a line is not part of it */
        if (le == ls) {
            ++*n_blank;
            continue;
        }
        if (*ls == '#') {
            int64_t span[2] = {ls - buf, le - buf};
            if (grow_push(headers, span, sizeof span)) return -1;
            continue;
        }
        const char *t1 = field_end(ls, le); /* the timestamp */
        if (t1 == le) return 1;             /* no tab: the vectorised reader names the line */
        const char *n0 = t1 + 1, *q = field_end(n0, le);
        Py_ssize_t len = q - n0;
        int code = -1;
        if (names[last_code].len == len && memcmp(names[last_code].name, n0, (size_t)len) == 0) {
            code = last_code;
        } else {
            for (int k = 0; k < n_names; ++k)
                if (names[k].len == len && memcmp(names[k].name, n0, (size_t)len) == 0) {
                    code = last_code = k;
                    break;
                }
        }
        if (code < 0) {
            int64_t span[2] = {n0 - buf, q - buf};
            if (grow_push(unknown, span, sizeof span)) return -1;
            continue;
        }
        ++counts[code];
        if (code >= n_read) continue; /* skipped: the rest of the line is not read */
        Growable *tg = &times[code], *vg = &values[code];
        size_t row_bytes = sizeof(double) * (size_t)n_values[code];
        if (tg->used + sizeof(double) > tg->cap && grow(tg, sizeof(double))) return -1;
        if (vg->used + row_bytes > vg->cap && grow(vg, row_bytes)) return -1;
        double *t = (double *)(tg->data + tg->used), *row = (double *)(vg->data + vg->used);
        if (parse_number(ls, t1, end, t) != t1) return 1;
        for (int j = 0; j < n_values[code]; ++j) {
            if (q >= le) return 1; /* too few values */
            q = parse_number(q + 1, le, end, &row[j]);
            if (!q) return 1;
        }
        if (tg->used && t[0] < t[-1]) return 1; /* time goes backwards */
        tg->used += sizeof(double);
        vg->used += row_bytes;
    }
    for (int k = 0; k < n_read; ++k) { /* unix ms to s, as the vectorised reader does (t_ms / 1000) */
        double *t = (double *)times[k].data;
        for (size_t i = 0; i < times[k].used / sizeof(double); ++i) t[i] = t[i] / 1000.0;
    }
    return 0;
}

static PyObject *scan(PyObject *self, PyObject *args) {
    (void)self;
    Py_buffer view;
    PyObject *names_obj, *nvalues_obj;
    int quaternion;
    if (!PyArg_ParseTuple(args, "y*O!O!i", &view, &PyTuple_Type, &names_obj, &PyTuple_Type, &nvalues_obj,
                          &quaternion))
        return NULL;
    PyObject *result = NULL, *count_t = NULL, *table_t = NULL, *head_b = NULL, *unk_b = NULL;
    Name names[MAX_NAMES];
    int n_values[MAX_READ];
    Py_ssize_t counts[MAX_NAMES] = {0};
    Growable headers = {0}, unknown = {0}, times[MAX_READ], values[MAX_READ];
    memset(times, 0, sizeof times);
    memset(values, 0, sizeof values);
    Py_ssize_t n_names = PyTuple_GET_SIZE(names_obj), n_read = PyTuple_GET_SIZE(nvalues_obj);
    if (n_names > MAX_NAMES || n_read > MAX_READ || n_read > n_names || quaternion >= n_read) {
        PyErr_SetString(PyExc_ValueError, "too many names or read types, or quaternion not a read type");
        goto done;
    }
    for (Py_ssize_t k = 0; k < n_names; ++k) {
        char *s;
        if (PyBytes_AsStringAndSize(PyTuple_GET_ITEM(names_obj, k), &s, &names[k].len) < 0) goto done;
        names[k].name = s;
    }
    for (Py_ssize_t k = 0; k < n_read; ++k) {
        long v = PyLong_AsLong(PyTuple_GET_ITEM(nvalues_obj, k));
        if (v == -1 && PyErr_Occurred()) goto done;
        if (v < 1 || v > MAX_VALUES || (k == quaternion && v != 3)) {
            PyErr_SetString(PyExc_ValueError, "n_values must lie in 1..16 (3 for the quaternion type)");
            goto done;
        }
        n_values[k] = (int)v;
    }
    const char *point = localeconv()->decimal_point;
    if (!point || strcmp(point, ".") != 0) { /* strtod would read another decimal point */
        result = Py_NewRef(Py_None);
        goto done;
    }
    Py_ssize_t n_lines = 0, n_blank = 0;
    int rc;
    Py_BEGIN_ALLOW_THREADS;
    rc = scan_bytes(view.buf, view.len, names, (int)n_names, n_values, (int)n_read, &n_lines, &n_blank,
                    &headers, counts, &unknown, times, values);
    Py_END_ALLOW_THREADS;
    if (rc < 0) {
        PyErr_NoMemory();
        goto done;
    }
    if (rc > 0) {
        result = Py_NewRef(Py_None);
        goto done;
    }
    count_t = PyTuple_New(n_names);
    table_t = PyTuple_New(n_read);
    head_b = PyBytes_FromStringAndSize(headers.data, (Py_ssize_t)headers.used);
    unk_b = PyBytes_FromStringAndSize(unknown.data, (Py_ssize_t)unknown.used);
    if (!count_t || !table_t || !head_b || !unk_b) goto done;
    for (Py_ssize_t k = 0; k < n_names; ++k) {
        PyObject *c = PyLong_FromSsize_t(counts[k]);
        if (!c) goto done;
        PyTuple_SET_ITEM(count_t, k, c);
    }
    for (Py_ssize_t k = 0; k < n_read; ++k) {
        PyObject *t = PyBytes_FromStringAndSize(times[k].data, (Py_ssize_t)times[k].used), *v;
        if (k == quaternion) {
            size_t rows = values[k].used / (3 * sizeof(double));
            v = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)(rows * 4 * sizeof(double)));
            if (v) to_quaternions((const double *)values[k].data, rows, (double *)PyBytes_AS_STRING(v));
        } else {
            v = PyBytes_FromStringAndSize(values[k].data, (Py_ssize_t)values[k].used);
        }
        PyObject *pair = t && v ? PyTuple_Pack(2, t, v) : NULL;
        Py_XDECREF(t);
        Py_XDECREF(v);
        if (!pair) goto done;
        PyTuple_SET_ITEM(table_t, k, pair);
    }
    result = Py_BuildValue("(nnOOOO)", n_lines, n_blank, head_b, count_t, unk_b, table_t);
done:
    Py_XDECREF(count_t);
    Py_XDECREF(table_t);
    Py_XDECREF(head_b);
    Py_XDECREF(unk_b);
    free(headers.data);
    free(unknown.data);
    for (int k = 0; k < MAX_READ; ++k) {
        free(times[k].data);
        free(values[k].data);
    }
    PyBuffer_Release(&view);
    return result;
}

static PyMethodDef methods[] = {
    {"scan", scan, METH_VARARGS,
     "scan(data, names, n_values, quaternion) -> tuple | None: the one-pass scan of an Android sensor "
     "log (see the "
     "module source); None when the vectorised reader must read the file."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_android_scan", "Compiled one-pass scanner of Android sensor logs.", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__android_scan(void) { return PyModule_Create(&module); }
