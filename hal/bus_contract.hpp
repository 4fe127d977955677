// The HAL contract as compile-time traits: what a CAN bus backend and a clock must provide.
// Every template that takes a bus or a clock static_asserts its parameter against these, so a
// backend that drifts from the contract fails at the template that uses it, with this name.
// The behaviour behind the signatures is checked by one conformance suite run over every
// backend (tests/hal/bus_conformance.hpp).
//
//   Bus:   SendResult send(const can::CanFrame&, std::uint64_t deadline_us)
//          RecvResult receive(can::CanFrame*, std::uint64_t deadline_us)
//          bool set_filters(const CanFilter*, std::size_t)
//          BusStats stats() const
//   Clock: std::uint64_t now_us() const          (monotonic, microseconds)
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "hal/can_bus.hpp"

namespace auv::hal {

template <class B, class = void>
struct is_can_bus : std::false_type {};

template <class B>
struct is_can_bus<
    B,
    std::void_t<
        decltype(std::declval<B&>().send(std::declval<const can::CanFrame&>(), std::uint64_t{})),
        decltype(std::declval<B&>().receive(std::declval<can::CanFrame*>(), std::uint64_t{})),
        decltype(std::declval<B&>().set_filters(std::declval<const CanFilter*>(), std::size_t{})),
        decltype(std::declval<const B&>().stats())>>
    : std::bool_constant<std::is_same_v<decltype(std::declval<B&>().send(
                                            std::declval<const can::CanFrame&>(), std::uint64_t{})),
                                        SendResult> &&
                         std::is_same_v<decltype(std::declval<B&>().receive(
                                            std::declval<can::CanFrame*>(), std::uint64_t{})),
                                        RecvResult> &&
                         std::is_same_v<decltype(std::declval<B&>().set_filters(
                                            std::declval<const CanFilter*>(), std::size_t{})),
                                        bool> &&
                         std::is_same_v<decltype(std::declval<const B&>().stats()), BusStats>> {};

template <class B>
inline constexpr bool is_can_bus_v = is_can_bus<B>::value;

template <class C, class = void>
struct is_clock : std::false_type {};

template <class C>
struct is_clock<C, std::void_t<decltype(std::declval<const C&>().now_us())>>
    : std::bool_constant<
          std::is_same_v<decltype(std::declval<const C&>().now_us()), std::uint64_t>> {};

template <class C>
inline constexpr bool is_clock_v = is_clock<C>::value;

}  // namespace auv::hal
