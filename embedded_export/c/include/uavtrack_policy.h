/*
 * uavtrack_policy.h: C interface of the uavtrack-policy reader (static library
 * libuavtrack_policy_c.a, crate embedded_export/c). Hand-kept; the crate's tests check that
 * its error codes and constants match the library.
 *
 * A policy file (embedded_export/FORMAT.md) is read in place from caller-owned memory (flash
 * or RAM). Nothing is allocated: the caller provides the bytes and a uavtrack_policy_t (on the
 * stack or static); no function panics or aborts. Every function returns 0 (UAVTRACK_POLICY_OK)
 * or an error code; null pointers give UAVTRACK_POLICY_E_NULL_POINTER.
 *
 * Use: open once (header, offsets, CRC-32), validate once at boot (decodes every block; after
 * it succeeds no lookup of a finite state or an in-range flat index fails), then look up. A
 * lookup decodes at most R rows of at most n1 runs, R * n1 <= 7281 (FORMAT.md, "Limits").
 * The bytes passed to uavtrack_policy_open must stay valid and unchanged while the struct is
 * used. The struct holds no pointer into itself and may be copied. Functions only read the
 * struct, so concurrent lookups on one struct are safe.
 */
#ifndef UAVTRACK_POLICY_H
#define UAVTRACK_POLICY_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The command code of a mixed state (a game policy): see uavtrack_policy_distribution. */
#define UAVTRACK_POLICY_MIXED 255
/* Largest |C|. */
#define UAVTRACK_POLICY_MAX_COMMANDS 15
/* Bytes of the config digest (uavtrack_policy_config_digest). */
#define UAVTRACK_POLICY_DIGEST_SIZE 32
/* The format version the library reads (FORMAT.md); other versions are refused with
 * UAVTRACK_POLICY_E_UNSUPPORTED_VERSION. */
#define UAVTRACK_POLICY_FORMAT_VERSION 2
/* 64-bit words of the reader's parsed header inside uavtrack_policy_t. */
#define UAVTRACK_POLICY_READER_WORDS 64

typedef enum uavtrack_policy_error {
    UAVTRACK_POLICY_OK = 0,
    /* 1 ... 23: the reader's errors (uavtrack_policy::Error, in its order). */
    UAVTRACK_POLICY_E_TRUNCATED = 1,
    UAVTRACK_POLICY_E_BAD_MAGIC = 2,
    UAVTRACK_POLICY_E_UNSUPPORTED_VERSION = 3,
    UAVTRACK_POLICY_E_BAD_HEADER = 4,
    UAVTRACK_POLICY_E_UNKNOWN_FLAGS = 5,
    UAVTRACK_POLICY_E_CHECKSUM = 6,
    UAVTRACK_POLICY_E_BAD_AXIS = 7,
    UAVTRACK_POLICY_E_BAD_DIMENSIONS = 8,
    UAVTRACK_POLICY_E_BAD_COMMANDS = 9,
    UAVTRACK_POLICY_E_BAD_STAGE_TABLE = 10,
    UAVTRACK_POLICY_E_OFFSET_OUT_OF_RANGE = 11,
    UAVTRACK_POLICY_E_BAD_BLOCK_INDEX = 12,
    UAVTRACK_POLICY_E_BAD_CHECKPOINTS = 13,
    UAVTRACK_POLICY_E_BAD_MIXED_TABLE = 14,
    UAVTRACK_POLICY_E_BAD_VALUES = 15,
    UAVTRACK_POLICY_E_CORRUPT = 16,
    UAVTRACK_POLICY_E_MIXED_MISSING = 17,
    UAVTRACK_POLICY_E_STAGE_OUT_OF_RANGE = 18,
    UAVTRACK_POLICY_E_INDEX_OUT_OF_RANGE = 19,
    UAVTRACK_POLICY_E_NON_FINITE_STATE = 20,
    UAVTRACK_POLICY_E_BAD_FILE_SIZE = 21,
    UAVTRACK_POLICY_E_BAD_LENGTH_CODE = 22,
    UAVTRACK_POLICY_E_BAD_CHECKPOINT_SPACING = 23,
    /* The C interface's own. */
    UAVTRACK_POLICY_E_NULL_POINTER = 100,
    UAVTRACK_POLICY_E_NOT_OPEN = 101,
    UAVTRACK_POLICY_E_NO_VALUES = 102,
    UAVTRACK_POLICY_E_BUFFER_TOO_SMALL = 103,
    UAVTRACK_POLICY_E_UNKNOWN = 199,
} uavtrack_policy_error_t;

/* An opened policy. Allocate it yourself; uavtrack_policy_open fills it. `data` and `len` may
 * be read; the rest is the library's. About 0.5 KiB. */
typedef struct uavtrack_policy {
    const uint8_t *data; /* the file's first byte */
    size_t len;          /* the file's size (bytes past it are ignored) */
    uint32_t state;      /* private: set when opened */
    uint32_t reserved;
    uint64_t reader[UAVTRACK_POLICY_READER_WORDS]; /* private: the parsed header */
} uavtrack_policy_t;

/* sizeof(uavtrack_policy_t) as the library was built (check it against your header's). */
size_t uavtrack_policy_struct_size(void);

/* Opens len bytes at data (magic, version, sizes, every section offset and length, CRC-32). */
int uavtrack_policy_open(const uint8_t *data, size_t len, uavtrack_policy_t *out);

/* Decodes every block of every stage once: segment lengths, zero padding, every symbol, a
 * distribution for every mixed state. Call it at boot; after it returns 0, lookups of finite
 * states and in-range flat indices at in-range slots never fail. */
int uavtrack_policy_validate(const uavtrack_policy_t *p);

/* The command at zeta = (x m, y m, heading rad, roll rad, target speed m/s) of stage slot
 * `slot` (slot 0 holds stage 0 in files written by uavtrack): *command is an index into C, or
 * UAVTRACK_POLICY_MIXED at a mixed state. */
int uavtrack_policy_lookup(const uavtrack_policy_t *p, uint32_t slot, const float zeta[5],
                           uint8_t *command);

/* The same at a flat state index (zeta1 fastest, FORMAT.md). */
int uavtrack_policy_lookup_flat(const uavtrack_policy_t *p, uint32_t slot, uint32_t flat,
                                uint8_t *command);

/* The flat index of the grid state nearest zeta (the quantization lookup uses). */
int uavtrack_policy_flat_index(const uavtrack_policy_t *p, const float zeta[5], uint32_t *flat);

/* The action's distribution over C at `flat`: probs[i] = probability of command i (one-hot at
 * a pure state, units of 2^-15 at a mixed one). n >= uavtrack_policy_n_commands(p) (else
 * UAVTRACK_POLICY_E_BUFFER_TOO_SMALL); entries past |C| are set to 0. `command` may be NULL. */
int uavtrack_policy_distribution(const uavtrack_policy_t *p, uint32_t slot, uint32_t flat,
                                 float *probs, size_t n, uint8_t *command);

/* The stored value V_k at `flat` (16-bit quantized); UAVTRACK_POLICY_E_NO_VALUES if the stage
 * stores none. */
int uavtrack_policy_value(const uavtrack_policy_t *p, uint32_t slot, uint32_t flat,
                          float *value);

/* Roll command `index` of C, in radians. */
int uavtrack_policy_command_rad(const uavtrack_policy_t *p, uint32_t index, float *rad);

/* The slot of stage number `number`; UAVTRACK_POLICY_E_STAGE_OUT_OF_RANGE if not stored. */
int uavtrack_policy_find_stage(const uavtrack_policy_t *p, uint32_t number, uint32_t *slot);

/* Copies the config digest (the SHA-256 of the configuration the policy was solved from, as
 * 32 bytes; all zeros when none was recorded) to out[0 .. UAVTRACK_POLICY_DIGEST_SIZE). */
int uavtrack_policy_config_digest(const uavtrack_policy_t *p, uint8_t *out);

/* The format version the library reads (UAVTRACK_POLICY_FORMAT_VERSION as built). */
uint32_t uavtrack_policy_format_version(void);

/* Sizes (0 when p is NULL or not opened). */
uint32_t uavtrack_policy_n_states(const uavtrack_policy_t *p);
uint32_t uavtrack_policy_n_stages(const uavtrack_policy_t *p);
uint32_t uavtrack_policy_n_commands(const uavtrack_policy_t *p);

/* A static NUL-terminated description of an error code ("success" for 0). */
const char *uavtrack_policy_strerror(int code);

#ifdef __cplusplus
}
#endif

#endif /* UAVTRACK_POLICY_H */
