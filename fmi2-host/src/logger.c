/* The host's fmi2CallbackLogger. C because the callback is variadic (printf-style), which
 * stable Rust cannot define. It formats the message with vsnprintf (measuring first, so
 * long messages are kept whole up to a bound) and hands it to a Rust sink carried in the
 * componentEnvironment pointer. Safe for a NULL environment, instance name, category or
 * format, and for any status value: the status is passed on as a plain int. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void (*fmi2_host_sink)(void *user, const char *instance, int status,
                               const char *category, const char *message, size_t len);

struct fmi2_host_env {
    fmi2_host_sink sink;
    void *user;
};

/* Messages longer than this are cut (an FMU cannot make the host allocate without bound). */
#define FMI2_HOST_MAX_MESSAGE (1u << 20)

void fmi2_host_logger(void *env, const char *instance, int status, const char *category,
                      const char *format, ...) {
    struct fmi2_host_env *e = (struct fmi2_host_env *)env;
    if (e == NULL || e->sink == NULL) {
        return;
    }
    if (format == NULL) {
        e->sink(e->user, instance, status, category, "<NULL message>", 14);
        return;
    }
    char small[1024];
    va_list ap, ap2;
    va_start(ap, format);
    va_copy(ap2, ap);
    int n = vsnprintf(small, sizeof small, format, ap);
    va_end(ap);
    if (n < 0) {
        va_end(ap2);
        e->sink(e->user, instance, status, category, "<unformattable message>", 23);
        return;
    }
    if ((size_t)n < sizeof small) {
        va_end(ap2);
        e->sink(e->user, instance, status, category, small, (size_t)n);
        return;
    }
    size_t len = (size_t)n < FMI2_HOST_MAX_MESSAGE ? (size_t)n : FMI2_HOST_MAX_MESSAGE;
    char *big = malloc(len + 1);
    if (big == NULL) {
        va_end(ap2);
        e->sink(e->user, instance, status, category, small, sizeof small - 1);
        return;
    }
    vsnprintf(big, len + 1, format, ap2);
    va_end(ap2);
    e->sink(e->user, instance, status, category, big, strlen(big));
    free(big);
}
