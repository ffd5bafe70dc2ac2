// Pinocchio's ABA on the robot's planar chains as straight-line code: cpp/generated/aba_{air,ground,flat}.c
// are CasADi's code generation of pinocchio::aba<casadi::SX> on a serial chain in the x-z plane with the
// model's figures as inputs (cpp/generate/generate_aba.cpp, scripts/generate_dynamics.py). The same
// algorithm, term for term, with the structural zeros of the plane folded away (≈ 4x fewer operations).
#pragma once

#include <pinocchio/multibody.hpp>

#include <string>
#include <vector>

namespace jumpbot {

using GeneratedAba = int (*)(const double** arg, double** res, long long int* iw, double* w, int mem);

// The generated ABA of a model and its parameter vector p (12 per joint, then gravity (gx, gz)):
// placement (c, s, x, z), inertia (m, cx, cz, Ixx, Ixz, Iyy, Izz), armature. ``why`` says what does not
// fit when it returns nullptr (the caller then runs pinocchio::aba).
GeneratedAba planar_aba(const pinocchio::Model& model, std::vector<double>& p, std::string& why);

}  // namespace jumpbot
