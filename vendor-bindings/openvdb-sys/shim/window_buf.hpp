// window_buf.hpp: a read-only stream buffer over a file whose seeks inside
// the bytes it holds cost no system call. Included by firehair_vdb.cpp
// inside its anonymous namespace (it uses that file's fail() and
// os_error()).
//
// The layout check walks a `.vdb` file node by node, seeking past each
// value block. libstdc++'s filebuf calls lseek and drops its buffer on every
// seekg, so the walk read 8 KiB again for each leaf: about 11,000 lseek and
// 3,000 read calls for one 0.6 MiB frame of the default shot. This buffer
// keeps a 64 KiB window read with pread: a seek inside it moves a pointer,
// a seek outside it reads from the new position on the next read.
// Positions past the end read as the end of the file, as with a filebuf.
//
//   WindowBuf buf(path);          // throws "cannot open the file: ..."
//   std::istream is(&buf);
//   is.seekg(0, std::ios_base::end);
//   const auto size = is.tellg(); // the file's size, from fstat

class WindowBuf : public std::streambuf {
  public:
    explicit WindowBuf(const std::string &path) : window_(1 << 16) {
        do {
            fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
        } while (fd_ < 0 && errno == EINTR);
        if (fd_ < 0) fail("cannot open the file: " + os_error(errno));
        struct stat st;
        if (::fstat(fd_, &st) != 0) {
            const int e = errno;
            ::close(fd_);
            fail("cannot read the file: " + os_error(e));
        }
        size_ = static_cast<int64_t>(st.st_size);
        setg(window_.data(), window_.data(), window_.data());
    }
    ~WindowBuf() override { ::close(fd_); }
    WindowBuf(const WindowBuf &) = delete;
    WindowBuf &operator=(const WindowBuf &) = delete;

  protected:
    int_type underflow() override {
        if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
        const int64_t at = position();
        ssize_t n;
        do {
            n = ::pread(fd_, window_.data(), window_.size(), static_cast<off_t>(at));
        } while (n < 0 && errno == EINTR);
        if (n < 0) fail("cannot read the file: " + os_error(errno));
        start_ = at;
        setg(window_.data(), window_.data(), window_.data() + n);
        return n == 0 ? traits_type::eof() : traits_type::to_int_type(*gptr());
    }

    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
        const int64_t from = dir == std::ios_base::beg ? 0 : dir == std::ios_base::cur ? position() : size_;
        return seek_to(from + static_cast<int64_t>(off));
    }

    pos_type seekpos(pos_type to, std::ios_base::openmode) override {
        return seek_to(static_cast<int64_t>(to));
    }

  private:
    int fd_ = -1;
    int64_t size_ = 0;
    int64_t start_ = 0; // the file position of window_[0]
    std::vector<char> window_;

    int64_t position() const { return start_ + (gptr() - eback()); }

    pos_type seek_to(int64_t to) {
        if (to < 0) return pos_type(off_type(-1));
        const int64_t held = egptr() - eback();
        if (to >= start_ && to <= start_ + held) {
            setg(eback(), eback() + (to - start_), egptr());
        } else {
            start_ = to; // read from here on the next underflow
            setg(window_.data(), window_.data(), window_.data());
        }
        return pos_type(static_cast<off_type>(to));
    }
};
