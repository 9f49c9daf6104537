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
/* The wind-library format version the library reads (FORMAT.md, "Wind libraries"). */
#define UAVTRACK_LIBRARY_FORMAT_VERSION 3
/* 64-bit words of the reader's parsed header inside uavtrack_library_t. */
#define UAVTRACK_LIBRARY_READER_WORDS 8

typedef enum uavtrack_policy_error {
    UAVTRACK_POLICY_OK = 0,
    /* 1 ... 26: the reader's errors (uavtrack_policy::Error, in its order). */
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
    UAVTRACK_POLICY_E_BAD_LIBRARY = 24,
    UAVTRACK_POLICY_E_LIBRARY_MISMATCH = 25,
    UAVTRACK_POLICY_E_BAD_WIND_SPEED = 26,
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

/*
 * Wind libraries (FORMAT.md, "Wind libraries"): one policy planned per wind speed W (members,
 * speeds strictly increasing), each cut into one slice per point of its wind-direction axis
 * zeta6 (the wind's direction relative to the target's heading, periodic; one point for a
 * member planned without wind). A slice is a complete policy file, read with the functions
 * above. The autopilot's wind estimate picks the member (the nearest speed, the lower on a
 * tie) and the slice (zeta6, eq. 19). The reader holds no physics: for a member planned in
 * wind, zeta1..zeta5 are the ground-frame relative state; a windless member (W = 0) was planned
 * on the paper's apparent state (eqs 28-29), which the caller computes when it flies that one
 * (uavtrack_library_select says which member an estimate picks).
 *
 * Use: open once (header, CRC-32, tables, and every slice opened with its own CRC-32), validate
 * once at boot, then either look up in one call (uavtrack_library_lookup: it parses the slice's
 * fixed tables again, O(5 + |C|) reads, then at most R rows of one block) or take the slice once
 * per change of member or direction (uavtrack_library_slice) and use uavtrack_policy_lookup.
 */

/* An opened wind library. Allocate it yourself; uavtrack_library_open fills it. */
typedef struct uavtrack_library {
    const uint8_t *data; /* the library's first byte */
    size_t len;          /* the library's size (bytes past it are ignored) */
    uint32_t state;      /* private: set when opened */
    uint32_t reserved;
    uint64_t reader[UAVTRACK_LIBRARY_READER_WORDS]; /* private: the parsed header */
} uavtrack_library_t;

/* sizeof(uavtrack_library_t) as the library was built. */
size_t uavtrack_library_struct_size(void);

/* The wind-library format version the library reads (UAVTRACK_LIBRARY_FORMAT_VERSION). */
uint32_t uavtrack_library_format_version(void);

/* Opens len bytes at data: header, CRC-32, member and slice tables, every slice. */
int uavtrack_library_open(const uint8_t *data, size_t len, uavtrack_library_t *out);

/* Decodes every body of every slice once (call it at boot). */
int uavtrack_library_validate(const uavtrack_library_t *lib);

/* Number of members (0 when lib is NULL or not opened). */
uint32_t uavtrack_library_n_members(const uavtrack_library_t *lib);

/* Member `member`'s wind speed (m/s) and number of wind directions; either output may be NULL. */
int uavtrack_library_member(const uavtrack_library_t *lib, uint32_t member, float *speed,
                            uint32_t *directions);

/* The member nearest wind_speed (m/s; UAVTRACK_POLICY_E_BAD_WIND_SPEED if negative or not
 * finite) and its direction index for zeta6 (rad); either output may be NULL. */
int uavtrack_library_select(const uavtrack_library_t *lib, float wind_speed, float zeta6,
                            uint32_t *member, uint32_t *direction);

/* Fills *out with the slice (member, direction): an opened policy for uavtrack_policy_*. */
int uavtrack_library_slice(const uavtrack_library_t *lib, uint32_t member, uint32_t direction,
                           uavtrack_policy_t *out);

/* The command at zeta = (x m, y m, heading rad, roll rad, target speed m/s, wind direction rad)
 * of stage slot `slot` under a wind estimate of speed wind_speed (m/s): *command as for
 * uavtrack_policy_lookup; *member (may be NULL) the member flown. */
int uavtrack_library_lookup(const uavtrack_library_t *lib, uint32_t slot, float wind_speed,
                            const float zeta[6], uint8_t *command, uint32_t *member);

/* Copies the library's digest (32 bytes) to out[0 .. UAVTRACK_POLICY_DIGEST_SIZE). */
int uavtrack_library_config_digest(const uavtrack_library_t *lib, uint8_t *out);

#ifdef __cplusplus
}
#endif

#endif /* UAVTRACK_POLICY_H */
