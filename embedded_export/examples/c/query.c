/*
 * query.c: the uavtrack-policy C interface from C. Opens a policy file, then answers one query
 * per line of standard input (one line of output each):
 *
 *   v                        validate        -> "ok" | "err CODE MESSAGE"
 *   f SLOT FLAT              flat lookup     -> "ok CMD VALUE P0 ... P(|C|-1)" | "err ..."
 *                            (CMD 255 = mixed, VALUE "none" when the stage stores no values)
 *   z SLOT Z1 Z2 Z3 Z4 Z5    lookup at zeta  -> "ok CMD FLAT" | "err ..."
 *   b SLOT COUNT             time COUNT lookups at pseudo-random flat indices
 *                                            -> "ok NS_PER_LOOKUP MAX_NS"
 *   d                        config digest   -> "ok HEX" (64 hex digits; all zeros: none)
 *
 * The first line is "open CODE MESSAGE"; after a successful open the second is
 * "info N_STATES N_STAGES N_COMMANDS C0 ... (rad)".
 *
 * A wind library (FORMAT.md, "Wind libraries"; its magic is "\x89UAVLIB\x1A") is opened with
 * uavtrack_library_open instead; the second line is "library N_MEMBERS W0 D0 W1 D1 ..." (speed,
 * directions) and the queries are
 *
 *   v                        validate        -> "ok" | "err ..."
 *   w SLOT W Z1 ... Z6       lookup in wind  -> "ok CMD MEMBER DIRECTION" | "err ..."
 *   s MEMBER DIR SLOT FLAT   slice lookup    -> "ok CMD" | "err ..."
 *   d                        library digest  -> "ok HEX"
 *
 * Build (from the repository root):
 *   cargo build -p uavtrack-policy-c --release
 *   cc -O2 -I embedded_export/c/include embedded_export/examples/c/query.c \
 *      target/release/libuavtrack_policy_c.a -o query      (add -lpthread -ldl -lm if needed)
 *   ./query embedded_export/tests/fixtures/stochastic.bin <<< "f 0 123"
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "uavtrack_policy.h"

static void print_err(int code) { printf("err %d %s\n", code, uavtrack_policy_strerror(code)); }

static void print_hex(const uint8_t *d) {
    printf("ok ");
    for (int i = 0; i < UAVTRACK_POLICY_DIGEST_SIZE; i++) printf("%02x", d[i]);
    printf("\n");
}

/* The queries of a wind library (see the top of the file). */
static int query_library(const uint8_t *data, size_t len) {
    if (sizeof(uavtrack_library_t) != uavtrack_library_struct_size()) {
        fprintf(stderr, "header and library disagree on sizeof(uavtrack_library_t)\n");
        return 2;
    }
    uavtrack_library_t lib;
    int rc = uavtrack_library_open(data, len, &lib);
    printf("open %d %s\n", rc, uavtrack_policy_strerror(rc));
    if (rc != UAVTRACK_POLICY_OK) return 1;
    uint32_t k = uavtrack_library_n_members(&lib);
    printf("library %u", k);
    for (uint32_t m = 0; m < k; m++) {
        float w = 0.0f;
        uint32_t n = 0;
        uavtrack_library_member(&lib, m, &w, &n);
        printf(" %.9g %u", w, n);
    }
    printf("\n");
    char line[512];
    while (fgets(line, sizeof line, stdin)) {
        unsigned slot = 0, member = 0, dir = 0, flat = 0;
        float w = 0.0f, z[6];
        if (line[0] == 'v') {
            rc = uavtrack_library_validate(&lib);
            if (rc) print_err(rc);
            else printf("ok\n");
        } else if (line[0] == 'd') {
            uint8_t digest[UAVTRACK_POLICY_DIGEST_SIZE];
            rc = uavtrack_library_config_digest(&lib, digest);
            if (rc) print_err(rc);
            else print_hex(digest);
        } else if (sscanf(line, "w %u %f %f %f %f %f %f %f", &slot, &w, &z[0], &z[1], &z[2], &z[3],
                          &z[4], &z[5]) == 8) {
            uint8_t cmd = 0;
            uint32_t m = 0, j = 0;
            rc = uavtrack_library_lookup(&lib, slot, w, z, &cmd, &m);
            if (rc == UAVTRACK_POLICY_OK) rc = uavtrack_library_select(&lib, w, z[5], NULL, &j);
            if (rc) print_err(rc);
            else printf("ok %u %u %u\n", cmd, m, j);
        } else if (sscanf(line, "s %u %u %u %u", &member, &dir, &slot, &flat) == 4) {
            uavtrack_policy_t slice;
            uint8_t cmd = 0;
            rc = uavtrack_library_slice(&lib, member, dir, &slice);
            if (rc == UAVTRACK_POLICY_OK) rc = uavtrack_policy_lookup_flat(&slice, slot, flat, &cmd);
            if (rc) print_err(rc);
            else printf("ok %u\n", cmd);
        } else {
            printf("err -1 bad query\n");
        }
    }
    return 0;
}

static double now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s FILE.bin < queries\n", argv[0]);
        return 2;
    }
    if (sizeof(uavtrack_policy_t) != uavtrack_policy_struct_size()) {
        fprintf(stderr, "header and library disagree on sizeof(uavtrack_policy_t)\n");
        return 2;
    }
    FILE *fp = fopen(argv[1], "rb");
    if (!fp) {
        perror(argv[1]);
        return 2;
    }
    /* The example reads the file into memory; on the aircraft the bytes sit in flash. */
    size_t cap = 1 << 16, len = 0;
    uint8_t *data = malloc(cap);
    size_t got;
    while (data && (got = fread(data + len, 1, cap - len, fp)) > 0) {
        len += got;
        if (len == cap) {
            cap *= 2;
            data = realloc(data, cap);
        }
    }
    fclose(fp);
    if (!data) {
        fprintf(stderr, "out of memory\n");
        return 2;
    }

    static const uint8_t library_magic[8] = {0x89, 'U', 'A', 'V', 'L', 'I', 'B', 0x1a};
    if (len >= 8 && memcmp(data, library_magic, 8) == 0) {
        int lrc = query_library(data, len);
        free(data);
        return lrc;
    }

    uavtrack_policy_t policy;
    int rc = uavtrack_policy_open(data, len, &policy);
    printf("open %d %s\n", rc, uavtrack_policy_strerror(rc));
    if (rc != UAVTRACK_POLICY_OK) {
        free(data);
        return 1;
    }
    uint32_t nc = uavtrack_policy_n_commands(&policy);
    printf("info %u %u %u", uavtrack_policy_n_states(&policy), uavtrack_policy_n_stages(&policy),
           nc);
    for (uint32_t i = 0; i < nc; i++) {
        float rad = 0.0f;
        uavtrack_policy_command_rad(&policy, i, &rad);
        printf(" %.9g", rad);
    }
    printf("\n");

    char line[512];
    while (fgets(line, sizeof line, stdin)) {
        unsigned slot = 0, flat = 0, count = 0;
        float z[5];
        if (line[0] == 'd') {
            uint8_t digest[UAVTRACK_POLICY_DIGEST_SIZE];
            rc = uavtrack_policy_config_digest(&policy, digest);
            if (rc) {
                print_err(rc);
                continue;
            }
            print_hex(digest);
        } else if (line[0] == 'v') {
            rc = uavtrack_policy_validate(&policy);
            if (rc) print_err(rc);
            else printf("ok\n");
        } else if (sscanf(line, "f %u %u", &slot, &flat) == 2) {
            float probs[UAVTRACK_POLICY_MAX_COMMANDS];
            uint8_t cmd = 0;
            float value = 0.0f;
            rc = uavtrack_policy_lookup_flat(&policy, slot, flat, &cmd);
            if (rc == UAVTRACK_POLICY_OK)
                rc = uavtrack_policy_distribution(&policy, slot, flat, probs,
                                                  UAVTRACK_POLICY_MAX_COMMANDS, NULL);
            if (rc) {
                print_err(rc);
                continue;
            }
            int vrc = uavtrack_policy_value(&policy, slot, flat, &value);
            printf("ok %u ", cmd);
            if (vrc == UAVTRACK_POLICY_OK) printf("%.9g", value);
            else if (vrc == UAVTRACK_POLICY_E_NO_VALUES) printf("none");
            else printf("error%d", vrc);
            for (uint32_t i = 0; i < nc; i++) printf(" %.9g", probs[i]);
            printf("\n");
        } else if (sscanf(line, "z %u %f %f %f %f %f", &slot, &z[0], &z[1], &z[2], &z[3],
                          &z[4]) == 6) {
            uint8_t cmd = 0;
            uint32_t f = 0;
            rc = uavtrack_policy_lookup(&policy, slot, z, &cmd);
            if (rc == UAVTRACK_POLICY_OK) rc = uavtrack_policy_flat_index(&policy, z, &f);
            if (rc) print_err(rc);
            else printf("ok %u %u\n", cmd, f);
        } else if (sscanf(line, "b %u %u", &slot, &count) == 2 && count > 0) {
            uint32_t n = uavtrack_policy_n_states(&policy), x = 2463534242u;
            unsigned sink = 0;
            double worst = 0.0, t0 = now_ns();
            rc = UAVTRACK_POLICY_OK;
            for (unsigned i = 0; i < count && rc == UAVTRACK_POLICY_OK; i++) {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                uint8_t cmd = 0;
                double a = now_ns();
                rc = uavtrack_policy_lookup_flat(&policy, slot, x % n, &cmd);
                double d = now_ns() - a;
                if (d > worst) worst = d;
                sink += cmd;
            }
            double per = (now_ns() - t0) / count;
            if (rc) print_err(rc);
            else printf("ok %.1f %.1f %u\n", per, worst, sink & 1u);
        } else {
            printf("err -1 bad query\n");
        }
    }
    free(data);
    return 0;
}
