// One declaration per field across the languages (STYLE.md; MuJoCo's mjxmacro.h): a struct of the run
// specification or of its output lists its fields once, right after its definition,
//
//   struct PDSpec { Vector kp, kd; bool gravity = false; };
//   NNSMC_FIELDS(PDSpec, kp, kd, gravity)
//
// and the binding layer (bindings.cpp: the Python class, its attributes and its `fields` tuple) and
// the Python copier (nnsmc_pin.boundary) iterate over that list by name. A field added to
// the struct but not to its list is invisible to Python, and the copier refuses a Python part whose
// fields differ from the list, naming the field.
#pragma once

namespace nnsmc {

// Fields<T>::name is the struct's name (its Python class's), Fields<T>::each(f) calls
// f("field", &T::field) for every listed field, in order.
template <class T>
struct Fields;

}  // namespace nnsmc

#define NNSMC_FIELDS_EXPAND_(x) x
#define NNSMC_FIELD_(name) f(#name, &Self::name);
#define NNSMC_FE_1_(m, x) m(x)
#define NNSMC_FE_2_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_1_(m, __VA_ARGS__))
#define NNSMC_FE_3_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_2_(m, __VA_ARGS__))
#define NNSMC_FE_4_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_3_(m, __VA_ARGS__))
#define NNSMC_FE_5_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_4_(m, __VA_ARGS__))
#define NNSMC_FE_6_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_5_(m, __VA_ARGS__))
#define NNSMC_FE_7_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_6_(m, __VA_ARGS__))
#define NNSMC_FE_8_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_7_(m, __VA_ARGS__))
#define NNSMC_FE_9_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_8_(m, __VA_ARGS__))
#define NNSMC_FE_10_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_9_(m, __VA_ARGS__))
#define NNSMC_FE_11_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_10_(m, __VA_ARGS__))
#define NNSMC_FE_12_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_11_(m, __VA_ARGS__))
#define NNSMC_FE_13_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_12_(m, __VA_ARGS__))
#define NNSMC_FE_14_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_13_(m, __VA_ARGS__))
#define NNSMC_FE_15_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_14_(m, __VA_ARGS__))
#define NNSMC_FE_16_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_15_(m, __VA_ARGS__))
#define NNSMC_FE_17_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_16_(m, __VA_ARGS__))
#define NNSMC_FE_18_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_17_(m, __VA_ARGS__))
#define NNSMC_FE_19_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_18_(m, __VA_ARGS__))
#define NNSMC_FE_20_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_19_(m, __VA_ARGS__))
#define NNSMC_FE_21_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_20_(m, __VA_ARGS__))
#define NNSMC_FE_22_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_21_(m, __VA_ARGS__))
#define NNSMC_FE_23_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_22_(m, __VA_ARGS__))
#define NNSMC_FE_24_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_23_(m, __VA_ARGS__))
#define NNSMC_FE_25_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_24_(m, __VA_ARGS__))
#define NNSMC_FE_26_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_25_(m, __VA_ARGS__))
#define NNSMC_FE_27_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_26_(m, __VA_ARGS__))
#define NNSMC_FE_28_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_27_(m, __VA_ARGS__))
#define NNSMC_FE_29_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_28_(m, __VA_ARGS__))
#define NNSMC_FE_30_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_29_(m, __VA_ARGS__))
#define NNSMC_FE_31_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_30_(m, __VA_ARGS__))
#define NNSMC_FE_32_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_31_(m, __VA_ARGS__))
#define NNSMC_FE_33_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_32_(m, __VA_ARGS__))
#define NNSMC_FE_34_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_33_(m, __VA_ARGS__))
#define NNSMC_FE_35_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_34_(m, __VA_ARGS__))
#define NNSMC_FE_36_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_35_(m, __VA_ARGS__))
#define NNSMC_FE_37_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_36_(m, __VA_ARGS__))
#define NNSMC_FE_38_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_37_(m, __VA_ARGS__))
#define NNSMC_FE_39_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_38_(m, __VA_ARGS__))
#define NNSMC_FE_40_(m, x, ...) m(x) NNSMC_FIELDS_EXPAND_(NNSMC_FE_39_(m, __VA_ARGS__))
#define NNSMC_FE_PICK_(_1, _2, _3, _4, _5, _6, _7, _8, _9, _10, _11, _12, _13, _14, _15, _16, _17, _18, _19, _20, _21, _22, _23, _24, _25, _26, _27, _28, _29, _30, _31, _32, _33, _34, _35, _36, _37, _38, _39, _40, NAME, ...) NAME
#define NNSMC_FOR_EACH_(m, ...) \
  NNSMC_FIELDS_EXPAND_(NNSMC_FE_PICK_(__VA_ARGS__, NNSMC_FE_40_, NNSMC_FE_39_, NNSMC_FE_38_, NNSMC_FE_37_, NNSMC_FE_36_, NNSMC_FE_35_, NNSMC_FE_34_, NNSMC_FE_33_, NNSMC_FE_32_, NNSMC_FE_31_, NNSMC_FE_30_, NNSMC_FE_29_, NNSMC_FE_28_, NNSMC_FE_27_, NNSMC_FE_26_, NNSMC_FE_25_, NNSMC_FE_24_, NNSMC_FE_23_, NNSMC_FE_22_, NNSMC_FE_21_, NNSMC_FE_20_, NNSMC_FE_19_, NNSMC_FE_18_, NNSMC_FE_17_, NNSMC_FE_16_, NNSMC_FE_15_, NNSMC_FE_14_, NNSMC_FE_13_, NNSMC_FE_12_, NNSMC_FE_11_, NNSMC_FE_10_, NNSMC_FE_9_, NNSMC_FE_8_, NNSMC_FE_7_, NNSMC_FE_6_, NNSMC_FE_5_, NNSMC_FE_4_, NNSMC_FE_3_, NNSMC_FE_2_, NNSMC_FE_1_)(m, __VA_ARGS__))

// Declare the fields of `Type` (at most 40), inside namespace nnsmc.
#define NNSMC_FIELDS(Type, ...)                                          \
  template <>                                                            \
  struct Fields<Type> {                                                  \
    using Self = Type;                                                   \
    static constexpr const char* name = #Type;                           \
    template <class F>                                                   \
    static void each(F&& f) {                                            \
      NNSMC_FOR_EACH_(NNSMC_FIELD_, __VA_ARGS__)                         \
    }                                                                    \
  };
