#pragma once
// The contact friction law (plain enum, no Kokkos: the scene parameters hold one).
// friction_model as LF_DEM: 0 frictionless, 1 Coulomb (mu finite), 3 infinite friction (always
// static).
namespace lfdem {
enum class FrictionModel { None = 0, Coulomb = 1, Infinite = 3 };
}  // namespace lfdem
