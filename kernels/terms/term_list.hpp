#pragma once
// The list of the pair force terms that declare their own scene section (kernels/terms/*.hpp),
// in evaluation order after the contact springs (which every run has; their parameters are
// the scene's [contacts] section). An entry X(Name) needs NameInfo::section() (a TermSection)
// and a class NameTerm<Exec, DIM> : PairForceTerm<Exec, DIM> built from
// (TermValues internal, TermContext, TermValues as input). Adding a term: its file and one entry
// (with its #include) here; the scene parser, `lfdem scene --keys`, the resolved scene, the
// run header and the stress sums pick it up.
#include "kernels/terms/repulsion.hpp"

#define LFDEM_PAIR_TERMS(X) X(Repulsion)
