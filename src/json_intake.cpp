// The JSON intake (hdc/json_intake.h, json_dom.h): one SAX pass that builds the value with an
// explicit stack of open containers (no recursion on the input's depth) and refuses, as soon as it
// reads them, a text over its size limit, nesting deeper than kMaxJsonDepth and duplicate keys.
#include "json_dom.h"

#include <iterator>
#include <utility>
#include <vector>

#include "hdc/error.h"

namespace hdc {
namespace {

using nlohmann::json;

// A character iterator that records how far the parser has read, so that SAX events (which carry
// no position) can name a byte offset. nlohmann's lexer reads one character at a time and reads
// ahead only after a number, so at a key or a '[' / '{' event the count is exact.
class CountingIter {
 public:
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  CountingIter(const char* p, const char** read) : p_(p), read_(read) {}
  reference operator*() const { return *p_; }
  CountingIter& operator++() {
    *read_ = ++p_;
    return *this;
  }
  CountingIter operator++(int) {
    CountingIter old = *this;
    ++*this;
    return old;
  }
  bool operator==(const CountingIter& o) const { return p_ == o.p_; }
  bool operator!=(const CountingIter& o) const { return p_ != o.p_; }

 private:
  const char* p_;
  const char** read_;
};

// Messages quote keys and paths from the input: keep them short.
std::string clip(const std::string& s, std::size_t max = 120) {
  if (s.size() <= max) return s;
  return s.substr(0, max / 2) + "..." + s.substr(s.size() - max / 2);
}

class DomBuilder : public nlohmann::json_sax<json> {
 public:
  DomBuilder(const char* begin, const std::string& source, std::uint64_t base_offset, std::size_t max_top_members,
             const char* members_what, const char** read)
      : begin_(begin),
        source_(source),
        base_(base_offset),
        max_top_members_(max_top_members),
        members_what_(members_what),
        read_(read) {}

  json take() { return std::move(root_); }

  bool null() override { return put(json(nullptr)); }
  bool boolean(bool v) override { return put(json(v)); }
  bool number_integer(number_integer_t v) override { return put(json(v)); }
  bool number_unsigned(number_unsigned_t v) override { return put(json(v)); }
  bool number_float(number_float_t v, const string_t&) override { return put(json(v)); }
  bool string(string_t& v) override { return put(json(std::move(v))); }
  bool binary(binary_t& v) override { return put(json::binary(std::move(v))); }

  bool start_object(std::size_t) override { return open(json::object()); }
  bool start_array(std::size_t) override { return open(json::array()); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }

  bool key(string_t& k) override {
    Frame& f = stack_.back();
    if (f.value->contains(k))
      fail("duplicate key \"" + clip(k) + "\" in " + where() + " at byte " + std::to_string(key_offset()));
    if (stack_.size() == 1 && f.value->size() >= max_top_members_)
      fail("more than " + std::to_string(max_top_members_) + " " + members_what_ +
           " in the top-level object (the limit) at byte " + std::to_string(key_offset()));
    f.key = std::move(k);
    return true;
  }

  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& ex) override {
    fail("not valid JSON: " + clip(ex.what(), 400));
  }

 private:
  struct Frame {
    json* value;                  // the open array or object (stable: its parent does not change while it is open)
    const std::string* name;      // its key in the parent object, or null (top level or in an array)
    std::size_t index;            // its index in the parent array
    std::string key;              // an object's key whose value comes next
  };

  [[noreturn]] void fail(const std::string& what) const { throw Error(Status::Format, source_ + ": " + what); }

  std::uint64_t offset() const { return base_ + static_cast<std::uint64_t>(*read_ - begin_); }

  // The offset of the key just read: its opening quote, the last unescaped '"' before the closing one.
  std::uint64_t key_offset() const {
    const char* close = *read_ - 1;
    for (const char* p = close - 1; p >= begin_; --p) {
      if (*p != '"') continue;
      std::size_t backslashes = 0;
      for (const char* q = p - 1; q >= begin_ && *q == '\\'; --q) ++backslashes;
      if (backslashes % 2 == 0) return base_ + static_cast<std::uint64_t>(p - begin_);
    }
    return offset();
  }

  // The key path of the innermost open container ("inference", "joints[3]"), built only for messages.
  std::string path() const {
    std::string p;
    for (std::size_t i = 1; i < stack_.size(); ++i) {
      const Frame& f = stack_[i];
      if (f.name)
        p += (p.empty() ? "" : ".") + clip(*f.name, 60);
      else
        p += "[" + std::to_string(f.index) + "]";
    }
    return p;
  }

  std::string where() const {
    const std::string p = path();
    return p.empty() ? std::string("the top-level object") : "\"" + clip(p) + "\"";
  }

  // Places v where the next value goes; returns it (stable: see Frame::value) and, inside an object,
  // sets *name to its key there.
  json* place(json&& v, const std::string** name = nullptr) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Frame& f = stack_.back();
    if (f.value->is_array()) {
      auto& a = f.value->get_ref<json::array_t&>();
      a.push_back(std::move(v));
      return &a.back();
    }
    auto res = f.value->get_ref<json::object_t&>().emplace(std::move(f.key), std::move(v));
    if (name) *name = &res.first->first;
    return &res.first->second;
  }

  bool put(json&& v) {
    place(std::move(v));
    return true;
  }

  bool open(json&& container) {
    if (stack_.size() >= kMaxJsonDepth) {
      const std::uint64_t at = offset() == base_ ? base_ : offset() - 1;  // the '[' or '{' just read
      const std::string p = path();
      fail("nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels (the limit) at byte " +
           std::to_string(at) + (p.empty() ? "" : " in \"" + clip(p) + "\""));
    }
    const std::string* name = nullptr;
    const std::size_t index = stack_.empty() || !stack_.back().value->is_array() ? 0 : stack_.back().value->size();
    json* c = place(std::move(container), &name);
    stack_.push_back({c, name, index, {}});
    return true;
  }

  bool close() {
    stack_.pop_back();
    return true;
  }

  const char* begin_;
  const std::string& source_;
  std::uint64_t base_;
  std::size_t max_top_members_;
  const char* members_what_;
  const char** read_;
  json root_;
  std::vector<Frame> stack_;
};

}  // namespace

json parse_json(const char* begin, const char* end, const std::string& source, std::uint64_t max_bytes,
                std::uint64_t base_offset, std::size_t max_top_members, const char* members_what) {
  const auto size = static_cast<std::uint64_t>(end - begin);
  if (size > max_bytes)
    throw Error(Status::Format, source + ": JSON text of " + std::to_string(size) + " bytes exceeds the limit of " +
                                    std::to_string(max_bytes) + " bytes");
  const char* read = begin;
  DomBuilder dom(begin, source, base_offset, max_top_members, members_what, &read);
  // sax_parse reports syntax errors through DomBuilder::parse_error (which throws), so a false
  // return is not expected; treat it as invalid JSON all the same.
  if (!json::sax_parse(CountingIter(begin, &read), CountingIter(end, &read), &dom))
    throw Error(Status::Format, source + ": not valid JSON");
  return dom.take();
}

json parse_json(const std::string& text, const std::string& source, std::uint64_t max_bytes,
                std::uint64_t base_offset) {
  return parse_json(text.data(), text.data() + text.size(), source, max_bytes, base_offset);
}

void check_json(const std::string& text, const std::string& source, std::uint64_t max_bytes) {
  (void)parse_json(text, source, max_bytes);
}

std::string read_json_file(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  std::string text = read_input_file(path, what, max_bytes);
  check_json(text, path, max_bytes);
  return text;
}

}  // namespace hdc
