/* A real printf-style FMI 2.0 logger (C variadics cannot be defined in stable Rust):
 * formats the message and hands it to a Rust sink carried in the environment pointer. */
#include <stdarg.h>
#include <stdio.h>

typedef void (*fmi2_testkit_sink)(void *user, const char *instance, int status,
                                  const char *category, const char *message);

struct fmi2_testkit_env {
    fmi2_testkit_sink sink;
    void *user;
};

void fmi2_testkit_logger(void *env, const char *instance, int status, const char *category,
                         const char *format, ...) {
    char buf[8192];
    va_list ap;
    va_start(ap, format);
    vsnprintf(buf, sizeof buf, format, ap);
    va_end(ap);
    struct fmi2_testkit_env *e = (struct fmi2_testkit_env *)env;
    if (e && e->sink) {
        e->sink(e->user, instance, status, category, buf);
    }
}
