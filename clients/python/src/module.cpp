// module.cpp: the entry point of the Python extension augur._augur; the package augur
// (clients/python/augur/__init__.py) re-exports what it defines.
#include "bindings.hpp"

PYBIND11_MODULE(_augur, module) {
  module.doc() =
      "Augur's core (HMMs over symbols and over feature vectors, training, the normaliser, "
      "recognisers, encoders, the model codec) and "
      "its DDS client, for Python. Import the package `augur`, not this module.";
  augur::python::register_errors(module);
  augur::python::register_hmm(module);
  augur::python::register_training(module);
  augur::python::register_recognition(module);
  augur::python::register_density(module);
  augur::python::register_encoders(module);
  augur::python::register_client(module);
}
