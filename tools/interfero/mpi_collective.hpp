#pragma once
// The processes of `mpirun -np N interfero render|bench ...` (Open MPI), as the engine's Collective.
// MPI starts only when the command runs under mpirun (its environment says so); a plain run is one
// process and never touches MPI.
#include <memory>

#include <interfero/core/collective.hpp>

namespace interfero::tool {

class MpiWorld {
 public:
  // Initialises MPI when this process was started by mpirun (null otherwise, or when the build has
  // no MPI).
  static std::unique_ptr<MpiWorld> start_if_launched(int& argc, char**& argv);
  ~MpiWorld();  // MPI_Finalize
  const Collective& processes() const { return *collective_; }

 private:
  MpiWorld() = default;
  std::unique_ptr<Collective> collective_;
};

}  // namespace interfero::tool
