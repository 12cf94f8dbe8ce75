#pragma once

// Strict YAML for every file OccNL reads (presets, recipes, trainer configurations, the benchmark's
// tables and profiles): a typo must never pass silently. Unknown keys, missing keys, ill-typed
// values and values outside their range are errors naming the file and the key:
//   FILE: SECTION: unknown key 'K' (allowed: ...)     FILE: SECTION.K: ill-typed value 'V'
//   FILE: missing key 'SECTION.K'                      FILE: SECTION.K must be RULE
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <functional>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "occ/core/Error.hpp"

namespace occ::yaml {

/// Parses `text`; `what` names it in messages ("WHAT: not valid YAML (...)").
YAML::Node LoadText(const std::string& text, const std::string& what);
/// Parses a file ("FILE: cannot open" / "FILE: not valid YAML (...)").
YAML::Node LoadFile(const std::filesystem::path& path);

/// Where a value sits: the file (or text) and the dotted path of its section.
struct Where {
    Where(std::string file_name = "", std::string section_path = "")
        : file(std::move(file_name)), section(std::move(section_path)) {}
    std::string file;
    std::string section;  ///< "" at the top level
    /// "FILE: SECTION" (or "FILE").
    std::string Text() const { return section.empty() ? file : file + ": " + section; }
    /// "FILE: SECTION.KEY" (or "FILE: KEY").
    std::string Key(const std::string& key) const {
        return file + ": " + (section.empty() ? key : section + "." + key);
    }
    Where Sub(const std::string& key) const {
        return {file, section.empty() ? key : section + "." + key};
    }
};

/// Throws naming the first key of the mapping `node` not in `keys`. An absent node passes; a
/// node that is not a mapping is an error.
void OnlyKeys(const YAML::Node& node, const std::set<std::string>& keys, const Where& where);

/// `v` as T; "FILE: SECTION.KEY: ill-typed value 'V'" otherwise.
template <typename T>
T As(const YAML::Node& v, const Where& where, const std::string& key) {
    try {
        return v.as<T>();
    } catch (const YAML::Exception&) {
        std::string text = YAML::Dump(v);
        if (text.size() > 40) text = text.substr(0, 40) + "...";
        Fail(where.Key(key), ": ill-typed value '", text, "'");
    }
}

/// node[key] as T; "FILE: missing key 'SECTION.KEY'" when absent.
template <typename T>
T Required(const YAML::Node& node, const std::string& key, const Where& where) {
    const YAML::Node v = node[key];
    if (!v) Fail(where.file, ": missing key '", where.Sub(key).section, "'");
    return As<T>(v, where, key);
}

/// node[key] as T, or `fallback` when absent.
template <typename T>
T Optional(const YAML::Node& node, const std::string& key, const Where& where, T fallback) {
    const YAML::Node v = node[key];
    if (!v) return fallback;
    return As<T>(v, where, key);
}

/// A rule on a value, for the message "KEY must be TEXT".
template <typename T>
struct Rule {
    const char* text = nullptr;  ///< null: no rule
    std::function<bool(const T&)> ok;
};

/// A mapping bound to C++ fields, so that each key is declared once for both directions: as a
/// Reader it reads every declared key that is present (absent keys keep the field's value),
/// checks each field's rule, and at Close() refuses the keys nobody declared; as a Writer it
/// emits the same keys, in the order declared (std::vector values in flow style).
class Fields {
  public:
    /// `node` may be absent (every field keeps its value).
    static Fields Reader(const YAML::Node& node, Where where) {
        if (node && !node.IsMap()) Fail(where.Text(), " must be a mapping");
        return Fields(node, nullptr, std::move(where));
    }
    static Fields Writer(YAML::Emitter& out) { return Fields(YAML::Node(), &out, {}); }

    bool Reading() const { return out_ == nullptr; }

    template <typename T>
    Fields& operator()(const char* key, T& value, Rule<T> rule = {}) {
        declared_.insert(key);
        if (Reading()) {
            if (const YAML::Node v = Get(key)) value = As<T>(v, where_, key);
            if (rule.ok && !rule.ok(value)) Fail(where_.Key(key), " must be ", rule.text);
        } else {
            *out_ << YAML::Key << key << YAML::Value;
            if constexpr (IsVector<T>::value) *out_ << YAML::Flow;
            *out_ << value;
        }
        return *this;
    }

    /// A sub-mapping: `body` declares its fields.
    Fields& Section(const char* key, const std::function<void(Fields&)>& body) {
        declared_.insert(key);
        if (Reading()) {
            Fields f = Reader(Get(key), where_.Sub(key));
            body(f);
            f.Close();
        } else {
            *out_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
            Fields f(YAML::Node(), out_, {});
            body(f);
            *out_ << YAML::EndMap;
        }
        return *this;
    }

    /// Declares a key read or written by the caller itself (a section of its own format).
    Fields& Declare(const char* key) {
        declared_.insert(key);
        return *this;
    }

    /// Reader: the keys of the mapping that were not declared are errors.
    void Close() const {
        if (Reading()) OnlyKeys(node_, declared_, where_);
    }

  private:
    template <typename T>
    struct IsVector : std::false_type {};
    template <typename T, typename A>
    struct IsVector<std::vector<T, A>> : std::true_type {};

    // node_[key] through the const operator: reading never writes into the document.
    YAML::Node Get(const char* key) const {
        const YAML::Node& n = node_;
        return n ? n[key] : n;
    }

    Fields(YAML::Node node, YAML::Emitter* out, Where where)
        : node_(std::move(node)), out_(out), where_(std::move(where)) {}

    YAML::Node node_;  // reading: the mapping (possibly absent)
    YAML::Emitter* out_;
    Where where_;
    std::set<std::string> declared_;
};

}  // namespace occ::yaml
