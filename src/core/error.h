// Error types of the compute core. Every message names the file (or object) and the problem,
// so that the CLI and the GUI can show it unchanged.
#pragma once

#include <stdexcept>
#include <string>

namespace sl {

// Base class of all errors the core reports for bad input or failed I/O.
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// A calibration file is missing, malformed, or holds invalid values.
class CalibrationError : public Error {
public:
    using Error::Error;
};

// A frame sequence is unreadable or inconsistent (count, size, bit depth).
class FrameError : public Error {
public:
    using Error::Error;
};

// A codec name is unknown or its parameters are invalid.
class CodecError : public Error {
public:
    using Error::Error;
};

// Writing or reading a point cloud failed.
class CloudIoError : public Error {
public:
    using Error::Error;
};

}  // namespace sl
