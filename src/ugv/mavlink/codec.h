#pragma once
// The MAVLink payload codec generated from one description per message.
//
// A message is a plain struct (messages.h) that describes its wire fields once,
// in the order of their definition (common.xml, or the project dialect of
// docs/firmware.md), in a static constexpr Fields():
//
//   static constexpr auto Fields() {
//     using M = CommandAck;
//     return FieldList(Base(Field<&M::command>("command"), Field<&M::result>("result")),
//                      Extensions(Field<&M::progress>("progress"), ...));
//   }
//
// A wire field is a scalar member (Field<&M::x>), one element of a std::array
// member (Elements<&M::acc, 0>("xacc", "yacc", "zacc") maps acc[0..2] to three
// scalar wire fields), or a std::array member sent as a MAVLink array
// (Field<&M::text>("text") for char[50]). From that list, at compile time:
//
//   - the wire order: base fields sorted by the size of their base type,
//     largest first, stable (MAVLink's rule), then extensions in the order given;
//   - every field's offset, the base length and the full payload length;
//   - CRC_EXTRA (crc.h), which CheckMessage static_asserts equal to the
//     published value in M::kCrcExtra, so a wrong name, type, order or array
//     length cannot compile (nor can a member described twice, or an array
//     member whose elements Elements<> leaves out);
//   - EncodeFields: one fixed-offset little-endian copy per field, straight
//     into the frame buffer;
//   - DecodeFields: the reverse, with MAVLink v2's zero-fill of a truncated
//     payload (missing trailing bytes, extensions an older sender lacks).
//
// There is no per-field run-time dispatch: each field's type, size and offset
// are template constants, so encoding a message compiles to a run of stores.

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>

#include "ugv/mavlink/crc.h"

namespace ugv::mavlink {

static_assert(std::endian::native == std::endian::little,
              "the payload codec copies little-endian values directly");

/// MAVLink's name of a wire scalar type (the CRC_EXTRA string); empty for a
/// type MAVLink has not.
template <class T>
inline constexpr std::string_view kWireTypeName{};
template <>
inline constexpr std::string_view kWireTypeName<char> = "char";
template <>
inline constexpr std::string_view kWireTypeName<std::uint8_t> = "uint8_t";
template <>
inline constexpr std::string_view kWireTypeName<std::int8_t> = "int8_t";
template <>
inline constexpr std::string_view kWireTypeName<std::uint16_t> = "uint16_t";
template <>
inline constexpr std::string_view kWireTypeName<std::int16_t> = "int16_t";
template <>
inline constexpr std::string_view kWireTypeName<std::uint32_t> = "uint32_t";
template <>
inline constexpr std::string_view kWireTypeName<std::int32_t> = "int32_t";
template <>
inline constexpr std::string_view kWireTypeName<std::uint64_t> = "uint64_t";
template <>
inline constexpr std::string_view kWireTypeName<std::int64_t> = "int64_t";
template <>
inline constexpr std::string_view kWireTypeName<float> = "float";
template <>
inline constexpr std::string_view kWireTypeName<double> = "double";

namespace detail {

template <class P>
struct MemberPointer;
template <class C, class T>
struct MemberPointer<T C::*> {
  using Class = C;
  using Type = T;
};

template <class T>
struct ArrayOf {
  static constexpr bool kIsArray = false;
  using Element = T;
  static constexpr std::size_t kSize = 1;
};
template <class T, std::size_t N>
struct ArrayOf<std::array<T, N>> {
  static constexpr bool kIsArray = true;
  using Element = T;
  static constexpr std::size_t kSize = N;
};

}  // namespace detail

/// Element value of a Field that is the whole member.
inline constexpr std::size_t kWholeMember = static_cast<std::size_t>(-1);

/// One wire field of a message: the member it is stored in (and, for one
/// element of a std::array member, the element index) and its wire name.
template <auto Member, std::size_t Element = kWholeMember>
struct Field {
  using MemberType = typename detail::MemberPointer<decltype(Member)>::Type;
  using Message = typename detail::MemberPointer<decltype(Member)>::Class;
  using Array = detail::ArrayOf<MemberType>;
  static constexpr bool kWholeMemberField = Element == kWholeMember;
  /// A MAVLink array (char text[50]): a whole std::array member.
  static constexpr bool kWireArray = kWholeMemberField && Array::kIsArray;
  using Scalar = std::conditional_t<kWholeMemberField && !Array::kIsArray, MemberType,
                                    typename Array::Element>;
  static constexpr std::size_t kCount = kWireArray ? Array::kSize : 1;
  static constexpr std::size_t kSize = sizeof(Scalar) * kCount;

  static_assert(!kWireTypeName<Scalar>.empty(), "a wire field needs a MAVLink scalar type");
  static_assert(kWholeMemberField || (Array::kIsArray && Element < Array::kSize),
                "Elements<> maps elements of a std::array member that exist");
  static_assert(kCount <= 255, "a MAVLink array has at most 255 elements");

  constexpr explicit Field(std::string_view wire_name) : name(wire_name) {}
  std::string_view name;

  static const void* Data(const Message& m) {
    if constexpr (kWholeMemberField) {
      return &(m.*Member);
    } else {
      return &(m.*Member)[Element];
    }
  }
  static void* Data(Message& m) {
    if constexpr (kWholeMemberField) {
      return &(m.*Member);
    } else {
      return &(m.*Member)[Element];
    }
  }
};

/// Consecutive elements First, First + 1, ... of a std::array member as scalar
/// wire fields named `names` (xacc, yacc, zacc; servo9_raw ... servo16_raw).
template <auto Member, std::size_t First = 0, class... Names>
constexpr auto Elements(Names... names) {
  return [&]<std::size_t... I>(std::index_sequence<I...>) {
    return std::tuple{Field<Member, First + I>(std::string_view(names))...};
  }
  (std::index_sequence_for<Names...>{});
}

namespace detail {

template <class T>
constexpr auto AsTuple(T field) {
  return std::tuple{field};
}
template <class... T>
constexpr auto AsTuple(std::tuple<T...> fields) {
  return fields;
}

template <class... Parts>
constexpr auto Flatten(Parts... parts) {
  return std::tuple_cat(AsTuple(parts)...);
}

}  // namespace detail

template <class Tuple>
struct BaseFields {
  Tuple fields;
};
template <class Tuple>
struct ExtensionFields {
  Tuple fields;
};

/// The base fields of a message, in definition order (Field or Elements).
template <class... Parts>
constexpr auto Base(Parts... parts) {
  auto t = detail::Flatten(parts...);
  return BaseFields<decltype(t)>{t};
}
/// The extension fields, in definition order.
template <class... Parts>
constexpr auto Extensions(Parts... parts) {
  auto t = detail::Flatten(parts...);
  return ExtensionFields<decltype(t)>{t};
}

/// A message's description: base fields, then extensions.
template <class B, class E = std::tuple<>>
struct FieldList {
  constexpr explicit FieldList(BaseFields<B> b, ExtensionFields<E> e = {})
      : base(b.fields), extensions(e.fields) {}
  B base;
  E extensions;
  static constexpr std::size_t kBaseCount = std::tuple_size_v<B>;
  static constexpr std::size_t kCount = kBaseCount + std::tuple_size_v<E>;
  /// All fields in definition order: base, then extensions.
  constexpr auto all() const { return std::tuple_cat(base, extensions); }
};

/// The wire layout of message M, from M::Fields() (indices are definition order).
template <class M>
struct Layout {
  static constexpr auto kFields = M::Fields();
  using Fields = std::remove_cvref_t<decltype(kFields)>;
  using All = decltype(kFields.all());
  static constexpr std::size_t kBaseCount = Fields::kBaseCount;
  static constexpr std::size_t kCount = Fields::kCount;
  template <std::size_t I>
  using FieldAt = std::tuple_element_t<I, All>;

  /// Definition indices in wire order: base fields stably sorted by scalar size
  /// (largest first), then the extensions as given.
  static constexpr std::array<std::size_t, kCount> kWireOrder = [] {
    constexpr std::array<std::size_t, kCount> scalar =
        []<std::size_t... I>(std::index_sequence<I...>) {
      return std::array<std::size_t, kCount>{sizeof(typename FieldAt<I>::Scalar)...};
    }
    (std::make_index_sequence<kCount>{});
    std::array<std::size_t, kCount> order{};
    for (std::size_t i = 0; i < kCount; ++i) order[i] = i;
    // Insertion sort: stable, and constexpr (std::stable_sort is not in C++20).
    for (std::size_t i = 1; i < kBaseCount; ++i) {
      for (std::size_t j = i; j > 0 && scalar[order[j - 1]] < scalar[order[j]]; --j) {
        std::swap(order[j - 1], order[j]);
      }
    }
    return order;
  }();

  static constexpr std::array<std::size_t, kCount> kSizes =
      []<std::size_t... I>(std::index_sequence<I...>) {
    return std::array<std::size_t, kCount>{FieldAt<I>::kSize...};
  }
  (std::make_index_sequence<kCount>{});

  /// Payload offset of each field (by definition index).
  static constexpr std::array<std::size_t, kCount> kOffset = [] {
    std::array<std::size_t, kCount> offset{};
    std::size_t pos = 0;
    for (std::size_t k = 0; k < kCount; ++k) {
      offset[kWireOrder[k]] = pos;
      pos += kSizes[kWireOrder[k]];
    }
    return offset;
  }();

  /// Payload length of the base fields (MAVLink 1's length, the minimum).
  static constexpr std::size_t kBaseLength = [] {
    std::size_t n = 0;
    for (std::size_t i = 0; i < kBaseCount; ++i) n += kSizes[i];
    return n;
  }();
  /// Payload length with every extension: what EncodeFields writes.
  static constexpr std::size_t kMaxLength = [] {
    std::size_t n = 0;
    for (std::size_t s : kSizes) n += s;
    return n;
  }();

  /// CRC_EXTRA computed from the description (crc.h).
  static constexpr std::uint8_t kCrcExtra = [] {
    const auto all = kFields.all();
    const auto defs = [&]<std::size_t... I>(std::index_sequence<I...>) {
      return std::array<FieldDef, kCount>{
          FieldDef{kWireTypeName<typename FieldAt<I>::Scalar>, std::get<I>(all).name,
                   static_cast<std::uint8_t>(FieldAt<I>::kWireArray ? FieldAt<I>::kCount : 0)}...};
    }
    (std::make_index_sequence<kCount>{});
    std::array<FieldDef, kBaseCount> wire{};
    for (std::size_t k = 0; k < kBaseCount; ++k) wire[k] = defs[kWireOrder[k]];
    return ComputeCrcExtra(M::kName, wire);
  }();
};

/// Writes every field of `m` (Layout<M>::kMaxLength bytes, untruncated) at `out`.
template <class M>
inline void EncodeFields(const M& m, std::uint8_t* out) {
  using L = Layout<M>;
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (std::memcpy(out + L::kOffset[I], L::template FieldAt<I>::Data(m),
                 L::template FieldAt<I>::kSize),
     ...);
  }
  (std::make_index_sequence<L::kCount>{});
}

/// Reads every field of `m` from a payload of `len` bytes; fields and bytes
/// beyond `len` read as zero (a longer payload's unknown tail is ignored).
template <class M>
inline void DecodeFields(const std::uint8_t* payload, std::size_t len, M& m) {
  using L = Layout<M>;
  const auto read = [&m](const std::uint8_t* in) {
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      (std::memcpy(L::template FieldAt<I>::Data(m), in + L::kOffset[I],
                   L::template FieldAt<I>::kSize),
       ...);
    }
    (std::make_index_sequence<L::kCount>{});
  };
  if (len >= L::kMaxLength) {
    read(payload);
    return;
  }
  // Truncated: zero-fill a copy of the message's size (at most 255 bytes, on
  // the stack) rather than testing each field against the length.
  std::array<std::uint8_t, L::kMaxLength> full{};
  if (len > 0) std::memcpy(full.data(), payload, len);
  read(full.data());
}

/// Length of a payload without its trailing zeros; the first byte always
/// stays (MAVLink v2 truncation).
inline std::size_t TruncatedLength(const std::uint8_t* payload, std::size_t len) {
  // Eight bytes per test: the zero tails of STATUSTEXT and WHEEL_DISTANCE are long.
  while (len > 8) {
    std::uint64_t w;
    std::memcpy(&w, payload + len - 8, 8);
    if (w != 0) break;
    len -= 8;
  }
  while (len > 1 && payload[len - 1] == 0) --len;
  return len;
}

namespace detail {

template <auto A, auto B>
constexpr bool SameMember() {
  if constexpr (std::is_same_v<decltype(A), decltype(B)>) {
    return A == B;
  } else {
    return false;
  }
}

template <class F>
struct FieldParts;
template <auto Member, std::size_t Element>
struct FieldParts<Field<Member, Element>> {
  static constexpr auto kMember = Member;
  static constexpr std::size_t kElement = Element;
};

/// Whether fields I and J store into the same bytes of the struct.
template <class FI, class FJ>
constexpr bool Overlap() {
  using PI = FieldParts<FI>;
  using PJ = FieldParts<FJ>;
  if constexpr (!SameMember<PI::kMember, PJ::kMember>()) {
    return false;
  } else {
    return PI::kElement == kWholeMember || PJ::kElement == kWholeMember ||
           PI::kElement == PJ::kElement;
  }
}

}  // namespace detail

/// The CRC_EXTRA check, a template of the computed value so that a failure
/// names it in the diagnostic ("in instantiation of CrcExtraCheck<M, 223>"):
/// that is how a new dialect message gets its kCrcExtra (docs/firmware.md).
template <class M, std::uint8_t kComputed>
struct CrcExtraCheck {
  static_assert(kComputed == M::kCrcExtra,
                "CRC_EXTRA of the field description differs from the published value: "
                "a field's name, type, definition order or array length is wrong, or a "
                "field is missing or extra");
  static constexpr bool kPassed = true;
};

/// The compile-time checks of one message description; true when they pass
/// (a failure stops the build with the message of the failed check).
template <class M>
constexpr bool CheckMessage() {
  using L = Layout<M>;
  static_assert(CrcExtraCheck<M, L::kCrcExtra>::kPassed);
  static_assert(L::kMaxLength <= 255, "a MAVLink payload has at most 255 bytes");
  static_assert(L::kBaseLength > 0, "a message has at least one base field");
  static_assert(M::kId < (1u << 24), "a MAVLink v2 message id has 24 bits");
  constexpr bool all_of_m = []<std::size_t... I>(std::index_sequence<I...>) {
    return (std::is_same_v<typename L::template FieldAt<I>::Message, M> && ...);
  }
  (std::make_index_sequence<L::kCount>{});
  static_assert(all_of_m, "every field of the description is a member of the message");
  constexpr bool disjoint = []<std::size_t... I>(std::index_sequence<I...>) {
    const auto row = []<std::size_t A, std::size_t... J>(std::integral_constant<std::size_t, A>,
                                                         std::index_sequence<J...>) {
      return (
          (A < J &&
           detail::Overlap<typename L::template FieldAt<A>, typename L::template FieldAt<J>>()) ||
          ...);
    };
    return !(row(std::integral_constant<std::size_t, I>{}, std::make_index_sequence<L::kCount>{}) ||
             ...);
  }
  (std::make_index_sequence<L::kCount>{});
  static_assert(disjoint, "a member (or array element) is described twice");
  // Elements<> must map every element of an array member: with no overlap,
  // that is as many fields naming the member as it has elements.
  constexpr bool arrays_covered = []<std::size_t... I>(std::index_sequence<I...>) {
    const auto covered = []<std::size_t A, std::size_t... J>(std::integral_constant<std::size_t, A>,
                                                             std::index_sequence<J...>) {
      using FA = typename L::template FieldAt<A>;
      if constexpr (FA::kWholeMemberField) {
        return true;
      } else {
        constexpr std::size_t same =
            (std::size_t{0} + ... +
             (detail::SameMember<detail::FieldParts<FA>::kMember,
                                 detail::FieldParts<typename L::template FieldAt<J>>::kMember>()
                  ? 1u
                  : 0u));
        return same == FA::Array::kSize;
      }
    };
    return (
        covered(std::integral_constant<std::size_t, I>{}, std::make_index_sequence<L::kCount>{}) &&
        ...);
  }
  (std::make_index_sequence<L::kCount>{});
  static_assert(arrays_covered, "Elements<> of a std::array member leave elements out");
  return true;
}

}  // namespace ugv::mavlink
