/*
 * firehair_vdb.h: the C interface of firehair's OpenVDB shim.
 *
 * Opaque handles, concrete grid types only (FloatGrid and Vec3fGrid). Grid
 * data crosses the boundary one 8x8x8 leaf at a time: the leaf's index-space
 * origin, its 512 values in OpenVDB leaf order (x&7)<<6 | (y&7)<<3 | (z&7)
 * (three floats per voxel, xyz interleaved, for vector grids) and its
 * 512-bit active mask as 8 little-endian 64-bit words (bit n of word n>>6).
 *
 * Every function returning int returns FH_VDB_OK (0) on success and
 * FH_VDB_ERROR otherwise; fh_vdb_last_error() then gives the reason. No C++
 * exception crosses this interface. Handles are not thread-safe; different
 * handles may be used from different threads.
 */
#ifndef FIREHAIR_VDB_H
#define FIREHAIR_VDB_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FH_VDB_OK 0
#define FH_VDB_ERROR 1

/* Value types. */
#define FH_VDB_TYPE_OTHER (-1)
#define FH_VDB_TYPE_FLOAT 0
#define FH_VDB_TYPE_VEC3F 1

/* Grid classes (values of openvdb::GridClass). */
#define FH_VDB_CLASS_UNKNOWN 0
#define FH_VDB_CLASS_LEVEL_SET 1
#define FH_VDB_CLASS_FOG_VOLUME 2
#define FH_VDB_CLASS_STAGGERED 3

/* Vector types (values of openvdb::VecType). */
#define FH_VDB_VEC_INVARIANT 0
#define FH_VDB_VEC_COVARIANT 1
#define FH_VDB_VEC_COVARIANT_NORMALIZE 2
#define FH_VDB_VEC_CONTRAVARIANT_RELATIVE 3
#define FH_VDB_VEC_CONTRAVARIANT_ABSOLUTE 4

/* Compression flags (values of openvdb::io::COMPRESS_*), OR-ed. */
#define FH_VDB_COMPRESS_NONE 0u
#define FH_VDB_COMPRESS_ZIP 1u
#define FH_VDB_COMPRESS_ACTIVE_MASK 2u
#define FH_VDB_COMPRESS_BLOSC 4u

/* Kinds of metadata value. */
#define FH_VDB_META_OTHER 0
#define FH_VDB_META_STRING 1
#define FH_VDB_META_FLOAT 2
#define FH_VDB_META_INT 3

/* Values per leaf. */
#define FH_VDB_LEAF_VOXELS 512

/* A grid (FloatGrid or Vec3fGrid), being built or read from a file. */
typedef struct FhVdbGrid FhVdbGrid;
/* A set of grids plus file metadata, to be written to one file. */
typedef struct FhVdbWriter FhVdbWriter;
/* An opened file: its grids (fully loaded), metadata and compression. */
typedef struct FhVdbFile FhVdbFile;
/* A metadata table borrowed from a grid, a writer or a file. */
typedef struct FhVdbMeta FhVdbMeta;

/* One metadata entry. `name` (and `text` of a string) stay valid until the
 * owner of the table is changed or freed; `type_name` and the `text` of any
 * other kind until the next fh_vdb_meta_get on this thread. */
typedef struct FhVdbMetaEntry {
    const char *name;
    /* OpenVDB's type name ("string", "float", "int64", "vec3i", ...). */
    const char *type_name;
    int kind;
    double number;   /* FH_VDB_META_FLOAT */
    int64_t integer; /* FH_VDB_META_INT (bool is 0 or 1) */
    const char *text; /* FH_VDB_META_STRING, or a rendering of any other value */
} FhVdbMetaEntry;

/* What a grid is; filled by fh_vdb_grid_info. */
typedef struct FhVdbGridInfo {
    char name[256];
    char value_type_name[32]; /* OpenVDB's name, e.g. "float", "vec3s" */
    int value_type;           /* FH_VDB_TYPE_* */
    int grid_class;           /* FH_VDB_CLASS_* */
    int vector_type;          /* FH_VDB_VEC_* */
    int save_half;            /* 1: floats stored as 16-bit halves */
    int linear;               /* 1: the transform is linear */
    double voxel_size[3];
    double translation[3];    /* world position of voxel (0,0,0)'s centre */
    /* world = M[:, 0..3] * index + M[:, 3] (exact for a linear transform:
     * rotation, shear and non-uniform scale included) */
    double index_to_world[3][4];
    float background[3];      /* [0] only for float grids */
    uint64_t leaf_count;
    uint64_t active_voxels;
    /* FH_VDB_COMPRESS_* flags the grid is stored with in its file (0 for a
     * grid not read from a file). */
    uint32_t compression;
} FhVdbGridInfo;

/* Thread-local message of the last failed call on this thread ("" if none). */
const char *fh_vdb_last_error(void);
/* OpenVDB library version, e.g. "10.0.1". */
const char *fh_vdb_library_version(void);
/* 1 if this OpenVDB build has Blosc compression. */
int fh_vdb_has_blosc(void);

/* ---- grids ---- */
/* A new empty grid with a linear transform (uniform voxel size, then a
 * translation to `translation`); `background` holds 1 or 3 floats. */
int fh_vdb_grid_new(int value_type, double voxel_size, const double translation[3],
                    const float *background, FhVdbGrid **out);
void fh_vdb_grid_free(FhVdbGrid *grid);
int fh_vdb_grid_set_name(FhVdbGrid *grid, const char *name);
int fh_vdb_grid_set_class(FhVdbGrid *grid, int grid_class);
int fh_vdb_grid_set_vector_type(FhVdbGrid *grid, int vector_type);
int fh_vdb_grid_set_save_half(FhVdbGrid *grid, int save_half);
/* Adds (or overwrites) one leaf: `origin` must be a multiple of 8; `values`
 * holds 512 (float) or 1536 (vec3) floats, `value_count` says which. */
int fh_vdb_grid_add_leaf(FhVdbGrid *grid, const int32_t origin[3], const float *values,
                         size_t value_count, const uint64_t mask[8]);
/* Describes a grid. Active tiles of the tree are first split into leaves,
 * so every active voxel is in one of the `leaf_count` leaves. */
int fh_vdb_grid_info(FhVdbGrid *grid, FhVdbGridInfo *out);
/* Reads leaf `index` (0 .. leaf_count) in the tree's order. */
int fh_vdb_grid_read_leaf(FhVdbGrid *grid, uint64_t index, int32_t origin[3], float *values,
                          size_t value_count, uint64_t mask[8]);
/* The grid's metadata table (borrowed; lives as long as the grid). */
FhVdbMeta *fh_vdb_grid_meta(FhVdbGrid *grid);

/* ---- metadata ---- */
int fh_vdb_meta_set_string(FhVdbMeta *meta, const char *name, const char *value);
int fh_vdb_meta_set_float(FhVdbMeta *meta, const char *name, float value);
int fh_vdb_meta_set_int(FhVdbMeta *meta, const char *name, int64_t value);
size_t fh_vdb_meta_count(const FhVdbMeta *meta);
/* Entry `index` in name order. */
int fh_vdb_meta_get(const FhVdbMeta *meta, size_t index, FhVdbMetaEntry *out);

/* ---- writing ---- */
int fh_vdb_writer_new(FhVdbWriter **out);
void fh_vdb_writer_free(FhVdbWriter *writer);
/* Adds a grid (shared, not copied: later changes to it are written too). */
int fh_vdb_writer_add_grid(FhVdbWriter *writer, const FhVdbGrid *grid);
FhVdbMeta *fh_vdb_writer_meta(FhVdbWriter *writer);
/* Writes every grid and the file metadata to `path` with FH_VDB_COMPRESS_* flags,
 * every grid with exactly these (OpenVDB's own writer drops zip for fog volumes).
 * Every write, seek and the close are checked: on failure the message is the
 * OS error ("No space left on device (os error 28)") and the file is partial
 * (the caller writes to a temporary name and removes it). */
int fh_vdb_writer_write(const FhVdbWriter *writer, const char *path, uint32_t compression);

/* ---- reading ---- */
/* Reads every grid. The file's layout is checked first: a file shorter than
 * its grid descriptors say, or with an impossible descriptor, mask, metadata
 * length or value block, fails with a message starting "truncated or
 * corrupt: ". A grid that would take more than `max_grid_bytes` in memory
 * (leaves, active tiles split into leaves, node tables), or a file whose
 * grids together would take more than `max_file_bytes`, is refused before
 * OpenVDB allocates it, naming the grid and both numbers. Messages are at
 * most about 1000 bytes of printable ASCII. */
int fh_vdb_file_open(const char *path, uint64_t max_grid_bytes, uint64_t max_file_bytes, FhVdbFile **out);
/* As fh_vdb_file_open, reading only the grids named in `names` (`count`
 * NUL-terminated names; the first grid of each name, in file order; a name
 * the file lacks is skipped). The whole layout is checked as for
 * fh_vdb_file_open, so a damaged file fails the same way; the budgets apply
 * to every grid of the file. */
int fh_vdb_file_open_grids(const char *path, uint64_t max_grid_bytes, uint64_t max_file_bytes,
                           const char *const *names, size_t count, FhVdbFile **out);
void fh_vdb_file_free(FhVdbFile *file);
size_t fh_vdb_file_grid_count(const FhVdbFile *file);
/* A new handle on grid `index` (free it with fh_vdb_grid_free). */
int fh_vdb_file_grid(const FhVdbFile *file, size_t index, FhVdbGrid **out);
FhVdbMeta *fh_vdb_file_meta(FhVdbFile *file);
/* The compression flags of the file's first grid (see FhVdbGridInfo for each grid's). */
uint32_t fh_vdb_file_compression(const FhVdbFile *file);

#ifdef __cplusplus
}
#endif

#endif
