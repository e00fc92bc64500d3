// firehair_vdb.cpp: the C++ side of firehair_vdb.h, over OpenVDB 10.
//
// One translation unit (OpenVDB's headers are slow to compile). Every
// extern "C" function runs its body through guard(), which turns any C++
// exception into FH_VDB_ERROR plus a thread-local message, so nothing
// unwinds or aborts across the C boundary. The free functions empty a tree
// before its destructor runs (release_trees), and reading splits active
// tiles on the calling thread, so no std::bad_alloc is thrown where it
// cannot be caught (a destructor, a TBB worker). Files are checked before
// OpenVDB reads them (layout_check.hpp, reading through window_buf.hpp); files are written by the checked
// writer (archive_writer.hpp).

#include "firehair_vdb.h"

#include <openvdb/openvdb.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

using openvdb::FloatGrid;
using openvdb::GridBase;
using openvdb::Vec3fGrid;

struct FhVdbGrid {
    explicit FhVdbGrid(GridBase::Ptr g, uint32_t c = 0) : grid(std::move(g)), compression(c) {}
    GridBase::Ptr grid;
    uint32_t compression; // FH_VDB_COMPRESS_* the grid was stored with (0 for a new grid)
    bool voxelized = false; // active tiles split into leaves (for reading)
    std::vector<const void *> leaves; // leaf pointers in tree order, built on first read
};

struct FhVdbWriter {
    openvdb::GridCPtrVec grids;
    openvdb::MetaMap meta;
};

struct FhVdbFile {
    std::vector<GridBase::Ptr> grids;
    std::vector<uint32_t> grid_compression; // per grid, in the order of `grids`
    openvdb::MetaMap::Ptr meta;
    uint32_t compression = 0;
};

namespace {

thread_local std::string last_error;
thread_local std::string meta_text; // rendering of a non-string metadata value
thread_local std::string meta_type; // its OpenVDB type name

void init_once() {
    static std::once_flag flag;
    std::call_once(flag, [] { openvdb::initialize(); });
}

// Longest error message handed to Rust (a corrupt file can make OpenVDB
// quote a string of any length read from it).
constexpr size_t MAX_ERROR_BYTES = 1000;

// `s` with control and non-ASCII bytes as '?', cut to `max` bytes with "...".
std::string printable(const std::string &s, size_t max) {
    std::string out;
    for (size_t i = 0; i < s.size() && out.size() < max; ++i) {
        const unsigned char c = static_cast<unsigned char>(s[i]);
        out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
    }
    if (s.size() > max) out += "...";
    return out;
}

template <typename F> int guard(F &&body) {
    try {
        init_once();
        body();
        last_error.clear();
        return FH_VDB_OK;
    } catch (const std::exception &e) {
        try {
            last_error = printable(e.what(), MAX_ERROR_BYTES);
        } catch (...) {
            last_error = "out of memory";
        }
    } catch (...) {
        last_error = "unknown C++ exception";
    }
    if (last_error.empty()) last_error = "unspecified OpenVDB error";
    return FH_VDB_ERROR;
}

[[noreturn]] void fail(const std::string &why) { throw std::runtime_error(why); }

// Empties the trees only `grids` hold before their destructors run:
// Tree::clear allocates a list of its nodes, and a std::bad_alloc thrown
// from inside a destructor ends the process (std::terminate). Here it is
// caught; a tree that cannot be emptied is left allocated (leaked) rather
// than destroyed, so no free function can abort.
template <typename Ptrs> bool release_trees(Ptrs &grids) {
    for (auto &g : grids) {
        if (!g || g.use_count() != 1) continue;
        try {
            g->clear();
        } catch (...) {
            return false;
        }
    }
    return true;
}

void need(const void *p, const char *what) {
    if (!p) fail(std::string("null ") + what);
}

openvdb::MetaMap *as_map(FhVdbMeta *m) { return reinterpret_cast<openvdb::MetaMap *>(m); }
const openvdb::MetaMap *as_map(const FhVdbMeta *m) {
    return reinterpret_cast<const openvdb::MetaMap *>(m);
}
FhVdbMeta *as_handle(openvdb::MetaMap *m) { return reinterpret_cast<FhVdbMeta *>(m); }

// Copies one leaf in or out of a typed tree; N is the floats per voxel.
template <typename GridT, int N> struct Leaves {
    using LeafT = typename GridT::TreeType::LeafNodeType;
    using ValueT = typename GridT::ValueType;

    static void add(GridBase &base, const openvdb::Coord &origin, const float *v,
                    const uint64_t mask[8]) {
        auto &grid = static_cast<GridT &>(base);
        LeafT *leaf = grid.tree().touchLeaf(origin);
        if (leaf->origin() != origin) fail("leaf origin is not a multiple of 8");
        for (openvdb::Index n = 0; n < LeafT::SIZE; ++n) leaf->setValueOnly(n, load(v + N * n));
        typename LeafT::NodeMaskType m;
        for (openvdb::Index w = 0; w < 8; ++w) m.template getWord<uint64_t>(w) = mask[w];
        leaf->setValueMask(m);
    }

    static void collect(FhVdbGrid &h) {
        auto &tree = static_cast<GridT &>(*h.grid).tree();
        tree.voxelizeActiveTiles(/*threaded=*/false); // no allocation on a TBB worker
        h.leaves.clear();
        for (auto it = tree.cbeginLeaf(); it; ++it) h.leaves.push_back(it.getLeaf());
    }

    static void read(const void *p, int32_t origin[3], float *v, uint64_t mask[8]) {
        const auto *leaf = static_cast<const LeafT *>(p);
        const openvdb::Coord o = leaf->origin();
        for (int i = 0; i < 3; ++i) origin[i] = o[i];
        for (openvdb::Index n = 0; n < LeafT::SIZE; ++n) store(leaf->getValue(n), v + N * n);
        for (openvdb::Index w = 0; w < 8; ++w)
            mask[w] = leaf->getValueMask().template getWord<uint64_t>(w);
    }

    static ValueT load(const float *p) {
        if constexpr (N == 1) return p[0];
        else return ValueT(p[0], p[1], p[2]);
    }
    static void store(const ValueT &x, float *p) {
        if constexpr (N == 1) p[0] = x;
        else for (int i = 0; i < 3; ++i) p[i] = x[i];
    }
};

int value_type_of(const GridBase &g) {
    if (g.isType<FloatGrid>()) return FH_VDB_TYPE_FLOAT;
    if (g.isType<Vec3fGrid>()) return FH_VDB_TYPE_VEC3F;
    return FH_VDB_TYPE_OTHER;
}

size_t floats_per_leaf(int value_type) {
    return value_type == FH_VDB_TYPE_VEC3F ? 3 * FH_VDB_LEAF_VOXELS : FH_VDB_LEAF_VOXELS;
}

void copy_name(char *dst, size_t cap, const std::string &src, const char *what) {
    if (src.size() >= cap) fail(std::string(what) + " longer than " + std::to_string(cap - 1) + " bytes");
    std::memcpy(dst, src.c_str(), src.size() + 1);
}

// Splits active tiles into leaves and lists the leaves, once per change.
void prepare_leaves(FhVdbGrid &h, int type) {
    if (h.voxelized) return;
    if (type == FH_VDB_TYPE_FLOAT) Leaves<FloatGrid, 1>::collect(h);
    else Leaves<Vec3fGrid, 3>::collect(h);
    h.voxelized = true;
}

// "No space left on device (os error 28)": the OS error as Rust prints it.
std::string os_error(int e) { return std::string(std::strerror(e)) + " (os error " + std::to_string(e) + ")"; }

#include "archive_writer.hpp"

#include "window_buf.hpp"

#include "layout_check.hpp"

// The body of the fh_vdb_file_open* calls: checks `path`'s layout against
// the budgets, opens it, starts the handle with the file metadata and the
// first grid's compression, and lets `read_grids(file, layout, handle)`
// read the grids the caller wants.
template <typename ReadGrids>
void open_checked(const char *path, uint64_t max_grid_bytes, uint64_t max_file_bytes, FhVdbFile **out,
                  ReadGrids read_grids) {
    need(path, "path");
    need(out, "output handle");
    LayoutCheck layout;
    layout.max_grid_bytes = max_grid_bytes;
    layout.max_file_bytes = max_file_bytes;
    layout.check(path);
    openvdb::io::File file(path);
    file.open(/*delayLoad=*/false);
    auto handle = std::make_unique<FhVdbFile>();
    handle->meta = file.getMetadata();
    handle->compression = layout.first_compression;
    read_grids(file, layout, *handle);
    file.close();
    *out = handle.release();
}

} // namespace

extern "C" {

const char *fh_vdb_last_error(void) { return last_error.c_str(); }

const char *fh_vdb_library_version(void) { return OPENVDB_LIBRARY_VERSION_STRING; }

int fh_vdb_has_blosc(void) { return openvdb::io::Archive::hasBloscCompression() ? 1 : 0; }

int fh_vdb_grid_new(int value_type, double voxel_size, const double translation[3],
                    const float *background, FhVdbGrid **out) {
    return guard([&] {
        need(translation, "translation");
        need(background, "background");
        need(out, "output handle");
        if (!(voxel_size > 0.0)) fail("voxel size must be positive");
        GridBase::Ptr g;
        if (value_type == FH_VDB_TYPE_FLOAT) g = FloatGrid::create(background[0]);
        else if (value_type == FH_VDB_TYPE_VEC3F)
            g = Vec3fGrid::create(openvdb::Vec3f(background[0], background[1], background[2]));
        else fail("unsupported value type " + std::to_string(value_type));
        auto xf = openvdb::math::Transform::createLinearTransform(voxel_size);
        xf->postTranslate(openvdb::Vec3d(translation[0], translation[1], translation[2]));
        g->setTransform(xf);
        *out = new FhVdbGrid(g);
    });
}

void fh_vdb_grid_free(FhVdbGrid *grid) {
    if (!grid) return;
    bool emptied = true;
    if (grid->grid && grid->grid.use_count() == 1) {
        try {
            grid->grid->clear(); // see release_trees
        } catch (...) {
            emptied = false;
        }
    }
    if (emptied) delete grid; // else leaked rather than aborting
}

int fh_vdb_grid_set_name(FhVdbGrid *grid, const char *name) {
    return guard([&] {
        need(grid, "grid");
        need(name, "name");
        grid->grid->setName(name);
    });
}

int fh_vdb_grid_set_class(FhVdbGrid *grid, int grid_class) {
    return guard([&] {
        need(grid, "grid");
        if (grid_class < FH_VDB_CLASS_UNKNOWN || grid_class > FH_VDB_CLASS_STAGGERED)
            fail("unknown grid class " + std::to_string(grid_class));
        grid->grid->setGridClass(static_cast<openvdb::GridClass>(grid_class));
    });
}

int fh_vdb_grid_set_vector_type(FhVdbGrid *grid, int vector_type) {
    return guard([&] {
        need(grid, "grid");
        if (vector_type < FH_VDB_VEC_INVARIANT || vector_type > FH_VDB_VEC_CONTRAVARIANT_ABSOLUTE)
            fail("unknown vector type " + std::to_string(vector_type));
        grid->grid->setVectorType(static_cast<openvdb::VecType>(vector_type));
    });
}

int fh_vdb_grid_set_save_half(FhVdbGrid *grid, int save_half) {
    return guard([&] {
        need(grid, "grid");
        grid->grid->setSaveFloatAsHalf(save_half != 0);
    });
}

int fh_vdb_grid_add_leaf(FhVdbGrid *grid, const int32_t origin[3], const float *values,
                         size_t value_count, const uint64_t mask[8]) {
    return guard([&] {
        need(grid, "grid");
        need(origin, "origin");
        need(values, "values");
        need(mask, "mask");
        const int type = value_type_of(*grid->grid);
        if (value_count != floats_per_leaf(type))
            fail("a leaf of this grid takes " + std::to_string(floats_per_leaf(type)) +
                 " floats, got " + std::to_string(value_count));
        const openvdb::Coord o(origin[0], origin[1], origin[2]);
        if (type == FH_VDB_TYPE_FLOAT) Leaves<FloatGrid, 1>::add(*grid->grid, o, values, mask);
        else Leaves<Vec3fGrid, 3>::add(*grid->grid, o, values, mask);
        grid->leaves.clear();
        grid->voxelized = false;
    });
}

int fh_vdb_grid_info(FhVdbGrid *grid, FhVdbGridInfo *out) {
    return guard([&] {
        need(grid, "grid");
        need(out, "output");
        const GridBase &g = *grid->grid;
        *out = FhVdbGridInfo{};
        copy_name(out->name, sizeof out->name, g.getName(), "grid name");
        copy_name(out->value_type_name, sizeof out->value_type_name, g.valueType(), "value type");
        out->value_type = value_type_of(g);
        out->grid_class = static_cast<int>(g.getGridClass());
        out->vector_type = static_cast<int>(g.getVectorType());
        out->save_half = g.saveFloatAsHalf() ? 1 : 0;
        out->linear = g.transform().isLinear() ? 1 : 0;
        const openvdb::Vec3d vs = g.voxelSize();
        const openvdb::Vec3d t = g.transform().indexToWorld(openvdb::Vec3d(0.0));
        for (int i = 0; i < 3; ++i) {
            out->voxel_size[i] = vs[i];
            out->translation[i] = t[i];
        }
        for (int j = 0; j < 3; ++j) {
            openvdb::Vec3d e(0.0);
            e[j] = 1.0;
            const openvdb::Vec3d col = g.transform().indexToWorld(e) - t;
            for (int i = 0; i < 3; ++i) out->index_to_world[i][j] = col[i];
        }
        for (int i = 0; i < 3; ++i) out->index_to_world[i][3] = t[i];
        if (out->value_type == FH_VDB_TYPE_FLOAT) {
            out->background[0] = static_cast<const FloatGrid &>(g).background();
        } else if (out->value_type == FH_VDB_TYPE_VEC3F) {
            const auto b = static_cast<const Vec3fGrid &>(g).background();
            for (int i = 0; i < 3; ++i) out->background[i] = b[i];
        }
        out->active_voxels = g.activeVoxelCount();
        out->compression = grid->compression;
        if (out->value_type != FH_VDB_TYPE_OTHER) {
            prepare_leaves(*grid, out->value_type);
            out->leaf_count = grid->leaves.size();
        }
    });
}

int fh_vdb_grid_read_leaf(FhVdbGrid *grid, uint64_t index, int32_t origin[3], float *values,
                          size_t value_count, uint64_t mask[8]) {
    return guard([&] {
        need(grid, "grid");
        need(origin, "origin");
        need(values, "values");
        need(mask, "mask");
        const int type = value_type_of(*grid->grid);
        if (type == FH_VDB_TYPE_OTHER) fail("leaves of " + grid->grid->valueType() + " grids are not supported");
        if (value_count != floats_per_leaf(type))
            fail("a leaf of this grid holds " + std::to_string(floats_per_leaf(type)) + " floats");
        prepare_leaves(*grid, type);
        if (index >= grid->leaves.size()) fail("leaf index " + std::to_string(index) + " out of range");
        const void *leaf = grid->leaves[index];
        if (type == FH_VDB_TYPE_FLOAT) Leaves<FloatGrid, 1>::read(leaf, origin, values, mask);
        else Leaves<Vec3fGrid, 3>::read(leaf, origin, values, mask);
    });
}

FhVdbMeta *fh_vdb_grid_meta(FhVdbGrid *grid) {
    return grid ? as_handle(static_cast<openvdb::MetaMap *>(grid->grid.get())) : nullptr;
}

int fh_vdb_meta_set_string(FhVdbMeta *meta, const char *name, const char *value) {
    return guard([&] {
        need(meta, "metadata");
        need(name, "name");
        need(value, "value");
        as_map(meta)->insertMeta(name, openvdb::StringMetadata(value));
    });
}

int fh_vdb_meta_set_float(FhVdbMeta *meta, const char *name, float value) {
    return guard([&] {
        need(meta, "metadata");
        need(name, "name");
        as_map(meta)->insertMeta(name, openvdb::FloatMetadata(value));
    });
}

int fh_vdb_meta_set_int(FhVdbMeta *meta, const char *name, int64_t value) {
    return guard([&] {
        need(meta, "metadata");
        need(name, "name");
        as_map(meta)->insertMeta(name, openvdb::Int64Metadata(value));
    });
}

size_t fh_vdb_meta_count(const FhVdbMeta *meta) { return meta ? as_map(meta)->metaCount() : 0; }

int fh_vdb_meta_get(const FhVdbMeta *meta, size_t index, FhVdbMetaEntry *out) {
    return guard([&] {
        need(meta, "metadata");
        need(out, "output");
        const openvdb::MetaMap &map = *as_map(meta);
        if (index >= map.metaCount()) fail("metadata index out of range");
        auto it = map.beginMeta();
        std::advance(it, index);
        const openvdb::Metadata &m = *it->second;
        *out = FhVdbMetaEntry{};
        out->name = it->first.c_str();
        meta_type = m.typeName();
        out->type_name = meta_type.c_str();
        const std::string &type = meta_type;
        if (type == "string") {
            out->kind = FH_VDB_META_STRING;
            out->text = static_cast<const openvdb::StringMetadata &>(m).value().c_str();
            return;
        }
        meta_text = m.str();
        out->text = meta_text.c_str();
        if (type == "float" || type == "double") {
            out->kind = FH_VDB_META_FLOAT;
            out->number = type == "float" ? static_cast<const openvdb::FloatMetadata &>(m).value()
                                          : static_cast<const openvdb::DoubleMetadata &>(m).value();
        } else if (type == "int32" || type == "int64" || type == "bool") {
            out->kind = FH_VDB_META_INT;
            out->integer = type == "int32"   ? static_cast<const openvdb::Int32Metadata &>(m).value()
                           : type == "int64" ? static_cast<const openvdb::Int64Metadata &>(m).value()
                                             : static_cast<const openvdb::BoolMetadata &>(m).value();
        } else {
            out->kind = FH_VDB_META_OTHER;
        }
    });
}

int fh_vdb_writer_new(FhVdbWriter **out) {
    return guard([&] {
        need(out, "output handle");
        *out = new FhVdbWriter{};
    });
}

void fh_vdb_writer_free(FhVdbWriter *writer) { delete writer; } // its grids are the handles' (freed there)

int fh_vdb_writer_add_grid(FhVdbWriter *writer, const FhVdbGrid *grid) {
    return guard([&] {
        need(writer, "writer");
        need(grid, "grid");
        writer->grids.push_back(grid->grid);
    });
}

FhVdbMeta *fh_vdb_writer_meta(FhVdbWriter *writer) {
    return writer ? as_handle(&writer->meta) : nullptr;
}

int fh_vdb_writer_write(const FhVdbWriter *writer, const char *path, uint32_t compression) {
    return guard([&] {
        need(writer, "writer");
        need(path, "path");
        if ((compression & FH_VDB_COMPRESS_BLOSC) && !openvdb::io::Archive::hasBloscCompression())
            fail("this OpenVDB build has no Blosc compression");
        CheckedWriter().write_file(path, writer->grids, writer->meta, compression);
    });
}

int fh_vdb_file_open_grids(const char *path, uint64_t max_grid_bytes, uint64_t max_file_bytes,
                           const char *const *names, size_t count, FhVdbFile **out) {
    return guard([&] {
        need(path, "path"); // checked in the same order as fh_vdb_file_open's
        need(out, "output handle");
        if (count) need(names, "grid names");
        std::set<std::string> wanted;
        for (size_t i = 0; i < count; ++i) {
            need(names[i], "grid name");
            wanted.insert(names[i]);
        }
        open_checked(path, max_grid_bytes, max_file_bytes, out,
                     [&](openvdb::io::File &file, const LayoutCheck &layout, FhVdbFile &handle) {
                         // The first grid of each wanted name, in file order, with its flags.
                         for (const auto &[name, flags] : layout.grid_compression) {
                             if (!wanted.erase(name)) continue;
                             handle.grids.push_back(file.readGrid(name));
                             handle.grid_compression.push_back(flags);
                         }
                     });
    });
}

int fh_vdb_file_open(const char *path, uint64_t max_grid_bytes, uint64_t max_file_bytes, FhVdbFile **out) {
    return guard([&] {
        open_checked(path, max_grid_bytes, max_file_bytes, out,
                     [](openvdb::io::File &file, const LayoutCheck &layout, FhVdbFile &handle) {
                         const openvdb::GridPtrVecPtr grids = file.getGrids(); // keep alive while copying
                         handle.grids.assign(grids->begin(), grids->end());
                         // io::File::getGrids lists a file with offsets by grid name (a
                         // multimap: equal names in file order), so sort the flags the same way.
                         auto flags = layout.grid_compression;
                         std::stable_sort(flags.begin(), flags.end(),
                                          [](const auto &a, const auto &b) { return a.first < b.first; });
                         for (size_t i = 0; i < handle.grids.size(); ++i)
                             handle.grid_compression.push_back(
                                 flags.size() == handle.grids.size() ? flags[i].second : layout.first_compression);
                     });
    });
}

void fh_vdb_file_free(FhVdbFile *file) {
    if (file && release_trees(file->grids)) delete file;
}

size_t fh_vdb_file_grid_count(const FhVdbFile *file) { return file ? file->grids.size() : 0; }

int fh_vdb_file_grid(const FhVdbFile *file, size_t index, FhVdbGrid **out) {
    return guard([&] {
        need(file, "file");
        need(out, "output handle");
        if (index >= file->grids.size()) fail("grid index out of range");
        *out = new FhVdbGrid(file->grids[index], file->grid_compression[index]);
    });
}

FhVdbMeta *fh_vdb_file_meta(FhVdbFile *file) { return file ? as_handle(file->meta.get()) : nullptr; }

uint32_t fh_vdb_file_compression(const FhVdbFile *file) { return file ? file->compression : 0; }

} // extern "C"
