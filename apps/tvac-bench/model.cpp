// tvac-bench model show | save: a thermal model's matrices and time constants, or its file.

#include <Eigen/Core>
#include <iostream>

#include "analysis/replay.h"
#include "analysis/soak_offsets.h"
#include "apps/tvac-bench/shared.h"
#include "common/number_text.h"
#include "estimator/disturbance_observer.h"
#include "estimator/sensor_estimator.h"
#include "estimator/sensor_offsets.h"

namespace tvac::apps {

Command modelCommand() {
  return {{"model"},
          "show or save a thermal model",
          "Thermal model files (docs/formats.md): show one's matrices, or save one to edit.",
          nullptr,
          nullptr};
}

Command modelSaveCommand() {
  return {{"model", "save"},
          "write a model file to edit",
          "Writes a model file (default: the built-in Table 3 model) to FILE, to edit.",
          [](Options& o) {
            o.positional("FILE", "where to write the model (TOML, docs/formats.md)");
            o.option("model", "FILE", "model to write (default builtin:table3)");
          },
          [](const Options& args) {
            const auto model = modelFrom(args);
            estimator::saveModelFile(model, args.positional(0));
            std::cout << "wrote " << args.positional(0) << "\n";
            return cli::kExitOk;
          }};
}

Command modelOffsetsCommand() {
  return {
      {"model", "offsets"},
      "measure the payload's sensor offsets from a record's soaks, and keep them in a model",
      "Each run's opening segment of the record (a soak: the payload at the air's temperature)\n"
      "against the reference thermometer: each sensor's offset and its sd, per run and over all\n"
      "of them (docs/estimator.md, section 8.11). With --out, the model (--model) with the\n"
      "offsets is written there; every estimator built on it takes them off the readings.\n"
      "Exit 0 when the soaks told the offsets, 1 when none could (each run says why).",
      [](Options& o) {
        o.positional("RECORD", "a campaign record (CAMPAIGN.db)");
        o.option("run", "N", "only this run (default: every run)");
        o.option("model", "FILE", "the payload's model (default builtin:table3)");
        o.option("out", "FILE", "write the model with the offsets here");
      },
      [](const Options& args) {
        const auto file = modelFrom(args);
        const auto runs =
            analysis::recordSoakOffsets(args.positional(0), file.model, args.integer("run", 0, 0));
        std::vector<estimator::SoakOffsets> all;
        for (const auto& r : runs) {
          std::cout << "run " << r.run_id << " (" << r.profile
                    << "): " << r.offsets.text(file.model) << "\n";
          all.push_back(r.offsets);
        }
        const auto combined = estimator::combineSoakOffsets(all);
        if (!combined.measured()) {
          std::cout << "no offsets: no run's soak told them"
                    << (args.given("out") ? "; nothing written" : "") << "\n";
          return cli::kExitFailure;
        }
        std::cout << "over " << all.size() << " run(s): " << combined.text(file.model) << "\n";
        if (args.given("out")) {
          auto out = file;
          out.model = estimator::withSensorOffsets(file.model, combined);
          out.source = file.source + (file.source.empty() ? "" : "; ") + "sensor offsets from " +
                       args.positional(0) + " (tvac-bench model offsets)";
          estimator::saveModelFile(out, args.value("out", ""));
          std::cout << "wrote " << args.value("out", "") << "\n";
        }
        return cli::kExitOk;
      }};
}

Command modelShowCommand() {
  return {
      {"model", "show"},
      "print a model's A, B, B_d, time constants and observer poles",
      "Prints a thermal model's A, B, B_d (paper eq. 18), its time constants and the sensor\n"
      "estimator's weights. FILE defaults to builtin:table3.",
      [](Options& o) {
        o.positional("FILE", "model file or builtin:NAME (default builtin:table3)", false);
        o.option("model", "FILE", "model file (the same as FILE)");
        o.option("gain", "G",
                 "also print the observer's poles at this gain, W/(K s) (G or G0,G1,..)");
      },
      [](const Options& args) {
        if (args.hasPositional(0) && args.given("model"))
          args.fail("give the model as FILE or as --model, not both");
        const auto file =
            args.hasPositional(0) ? estimator::loadModelFile(args.positional(0)) : modelFrom(args);
        const auto& m = file.model;
        const Eigen::IOFormat f(6, 0, "  ", "\n", "  [", "]");
        std::cout << "model " << file.name << " (" << file.source << "), " << m.size() << " nodes:";
        for (int i = 0; i < m.size(); ++i) std::cout << " " << m.nodeName(i);
        std::cout << "\nheater on " << m.nodeName(m.parameters().heater_node) << "\n\nA (1/s):\n"
                  << m.continuous().a.format(f) << "\n\nB (K/J):\n"
                  << m.continuous().b.transpose().format(f) << "\n\nB_d (K/J), diagonal:\n"
                  << m.continuous().b_d.diagonal().transpose().format(f) << "\n\n";
        std::cout << "eig(A), 1/s:" << m.eigenvalues().real().transpose().format(f) << "\n";
        std::cout << "time constants with the air at a fixed temperature, s:";
        for (const double tau : m.timeConstants_s()) std::cout << " " << fixedText(tau, 1);
        const auto s = estimator::makeSensorEstimator(estimator::SensorVariant::kPhysical, m);
        std::cout << "\nsum g_i4 = " << m.totalAirConductance()
                  << " W/K; physical sensor estimator: a = 1/sum g_i4 = "
                  << s.disturbance_weight_k_per_w[0] << " K/W, node weights g_i4/sum g_i4 ="
                  << s.temperature_weight.transpose().format(f) << "\n";
        if (const auto& law = m.parameters().air_law) {
          std::cout << "air law: g_i4 (" << shortText(law->floor) << " + (1 - "
                    << shortText(law->floor) << ") (p / 101.325 kPa)^" << shortText(law->exponent)
                    << "): " << fixedText(law->factor(20.0), 3) << " of g_i4 at 20 kPa\n";
        } else {
          std::cout << "air law: none in the model (the Kalman filter's pressure_exponent)\n";
        }
        if (const auto& o = m.parameters().sensor_offset_c; o.size() == m.size()) {
          std::cout << "sensor offsets (taken off the readings), K:";
          for (int i = 0; i < m.size(); ++i)
            std::cout << " " << m.nodeName(i) << " " << fixedText(o[i], 3) << " +- "
                      << fixedText(m.parameters().sensor_offset_sd_c[i], 3);
          std::cout << "\n";
        }
        if (file.fit) {
          for (const auto& q : file.fit->parameters)
            if (!q.flag.empty()) std::cout << "fit: " << q.name << " " << q.flag << "\n";
          std::cout << "fit: on " << file.fit->runs.size() << " run(s); " << file.fit->law << "\n";
        }
        if (args.given("gain")) {
          const auto gain = gainFrom(args);
          checkGainFits(args, gain, file);
          std::cout << "\nobserver poles at G = " << analysis::formatGain(gain)
                    << " W/(K s) (envelope time constant, damping ratio):\n";
          for (const auto& p : estimator::observerPoles(m, gain)) {
            if (p.imag() < 0.0) continue;
            std::cout << "  " << fixedText(p.real(), 6)
                      << (p.imag() > 0 ? " ± " + fixedText(p.imag(), 6) + "i" : "") << " 1/s: tau "
                      << fixedText(-1.0 / p.real(), 1) << " s, zeta "
                      << fixedText(-p.real() / std::abs(p), 3) << "\n";
          }
        }
        return cli::kExitOk;
      }};
}

}  // namespace tvac::apps
