#include "Report.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "Util.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Version.hpp"
#include "occ/eval/Scores.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/OutputDir.hpp"
#include "occ/viz/Plugin.hpp"
#include "occ/viz/Render.hpp"

namespace occ::bench {

using json = nlohmann::json;

namespace {

constexpr const char* kReportFormat = "occnl-bench-report";
constexpr const char* kStatistics =
    "Each row ran once per seed. A cell is the mean over the seeds done, ± the half-width of "
    "its 95 % Student t-interval (t at n - 1 degrees of freedom times the sample standard "
    "deviation over sqrt(n)); one seed gives the value alone. Paired comparisons take the "
    "difference of two rows seed by seed, on the seeds both ran, with its 95 % t-interval and a "
    "two-sided paired t-test. A finding holds only when every difference it claims has an "
    "interval wholly above zero, does not hold when one lies wholly below, and is not resolved "
    "at S seeds otherwise.";

std::string SignedDiff(const PairedTest& t) {
    const Interval& d = t.difference;
    char buf[64];
    if (d.has_interval)
        std::snprintf(buf, sizeof buf, "%+.2f [%+.2f, %+.2f]", d.mean, d.Low(), d.High());
    else
        std::snprintf(buf, sizeof buf, "%+.2f", d.mean);
    return buf;
}

std::string TestCells(const PairedTest& t) {
    if (!std::isfinite(t.p)) return "- | -";
    char buf[64];
    if (std::isfinite(t.t))
        std::snprintf(buf, sizeof buf, "%.2f | %.3g", t.t, t.p);
    else
        std::snprintf(buf, sizeof buf, "%s | %.3g", t.t > 0 ? "+inf" : "-inf", t.p);
    return buf;
}

// Train ids in the paper's column order.
std::vector<int> PaperOrder(const Reference& ref) {
    const ClassTable& classes = io::DefaultClassTable();
    std::vector<int> ids;
    for (const std::string& name : ref.classes) {
        int id = -1;
        for (int c = 1; c < 20; ++c)
            if (eval::OfficialClassName(classes, c) == name) id = c;
        if (id < 0) Fail("paper.yaml: class '", name, "' is not a class of the class table");
        ids.push_back(id);
    }
    return ids;
}

std::string Delta(double ours, double paper) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%+.2f", ours - paper);
    return buf;
}

std::string HtmlEscape(const std::string& s) {
    std::string o;
    for (const char c : s) {
        switch (c) {
            case '<':
                o += "&lt;";
                break;
            case '>':
                o += "&gt;";
                break;
            case '&':
                o += "&amp;";
                break;
            case '"':
                o += "&quot;";
                break;
            default:
                o += c;
        }
    }
    return o;
}

std::string TexEscape(const std::string& s) {
    std::string o;
    for (const char c : s) {
        if (c == '%' || c == '&' || c == '_' || c == '#') o += '\\';
        o += c;
    }
    return o;
}

struct ReportRow {
    const RowSpec* spec = nullptr;
    std::vector<std::string> run_ids;  ///< one per seed of the plan
    std::string state;                 ///< "done", or what the runs not done are
    std::optional<RowNumbers> ours;    ///< over the seeds done
    int seeds_planned = 0;
    const RowNumbers* paper = nullptr;
    std::string Runs() const {
        std::string o;
        for (const std::string& id : run_ids) o += (o.empty() ? "" : " ") + id;
        return o;
    }
};

// "12.34 ± 0.56" over several seeds; "12.34" over one.
std::string Cell(double mean, const Interval& ci) {
    return ci.has_interval ? MeanPm(ci) : Fixed2(mean);
}

struct ReportTable {
    const TableSpec* spec = nullptr;
    std::vector<ReportRow> rows;
};

struct Provenance {
    std::string profile, description, data_note, model, grid, frames, devices, tools, packs, seeds;
    int runs_done = 0, runs_total = 0;
    double seconds = 0;
};

std::string JoinSet(const std::set<std::string>& s) {
    std::string o;
    for (const std::string& x : s) o += (o.empty() ? "" : ", ") + x;
    return o.empty() ? "none" : o;
}

RowSample SampleOf(const RunResult& r) { return {r.iou, r.miou, r.classes}; }

// --- Markdown -----------------------------------------------------------------------------------

std::string Markdown(const std::vector<ReportTable>& tables, const std::vector<Finding>& ours,
                     const std::vector<Finding>& paper, const std::vector<Comparison>& comparisons,
                     const Provenance& p, const std::vector<int>& order,
                     const std::vector<std::string>& plots) {
    const ClassTable& classes = io::DefaultClassTable();
    std::ostringstream o;
    o << "# OccNL benchmark report: profile `" << p.profile << "`\n\n";
    o << "> **These are not the paper's numbers.** They were produced by OccNL under the profile `"
      << p.profile << "` (" << p.description << "): " << p.data_note
      << ". The paper's numbers (ProtoOcc on SemanticKITTI at 256 x 256 x 32) are printed beside "
         "ours for reference; the differences compare two different settings.\n\n";
    o << "| | |\n|---|---|\n";
    o << "| profile | `" << p.profile << "`: " << p.description << " |\n";
    o << "| backbone | " << p.model << " |\n";
    o << "| grid | " << p.grid << " |\n";
    o << "| data | " << p.frames << " |\n";
    o << "| pack | " << p.packs << " |\n";
    o << "| device | " << p.devices << " |\n";
    o << "| tool | " << p.tools << " |\n";
    o << "| runs | " << p.runs_done << " of " << p.runs_total << " done, " << Fixed2(p.seconds / 60)
      << " min of training |\n";
    o << "| seeds | " << p.seeds << " |\n\n";
    o << "**Statistics.** " << kStatistics << "\n\n";
    o << "## Findings\n\nEach qualitative claim of the paper, tested on our numbers and, as a "
         "check of the test, on the paper's (docs/benchmark.md gives each test).\n\n";
    o << "| claim | ours | evidence (ours) | paper |\n|---|---|---|---|\n";
    for (std::size_t i = 0; i < ours.size(); ++i)
        o << "| " << ours[i].claim << " | **" << ours[i].verdict << "** | " << ours[i].evidence
          << " | " << paper[i].verdict << " |\n";
    o << "\n";
    if (!comparisons.empty()) {
        o << "## Paired comparisons\n\nEach method against the base method, and DPR-Occ against "
             "each baseline, at the same setting and on the same seeds: the mean difference "
             "(first minus second) with its 95 % t-interval, and the two-sided paired t-test "
             "(Student's t, n - 1 degrees of freedom) of the mIoU difference.\n\n";
        o << "| setting | method | against | seeds | mIoU diff [95 % CI] | t | p | IoU diff [95 % "
             "CI] | finding |\n|---|---|---|---:|---:|---:|---:|---:|---|\n";
        for (const Comparison& c : comparisons)
            o << "| " << c.setting << " | " << c.a << " | " << c.b << " | " << c.seeds.size()
              << " | " << SignedDiff(c.miou) << " | " << TestCells(c.miou) << " | "
              << SignedDiff(c.iou) << " | " << c.finding << " |\n";
        o << "\n";
    }
    for (const ReportTable& t : tables) {
        o << "## Table " << t.spec->table << ": " << t.spec->title << "\n\n";
        std::string head = "|", rule = "|";
        for (const std::string& c : t.spec->columns) {
            head += " " + c + " |";
            rule += "---|";
        }
        o << head << " seeds | IoU | paper | diff | mIoU | paper | diff | runs |\n"
          << rule << "---:|---:|---:|---:|---:|---:|---:|---|\n";
        for (const ReportRow& r : t.rows) {
            o << "|";
            for (const std::string& c : r.spec->cells) o << " " << c << " |";
            o << " " << (r.ours ? static_cast<int>(r.ours->samples.size()) : 0) << " of "
              << r.seeds_planned << " |";
            if (r.ours) {
                o << " " << Cell(r.ours->iou, r.ours->iou_ci) << " |";
            } else {
                o << " " << r.state << " |";
            }
            o << " " << (r.paper ? Fixed2(r.paper->iou) : "") << " | "
              << (r.ours && r.paper ? Delta(r.ours->iou, r.paper->iou) : "") << " | "
              << (r.ours ? Cell(r.ours->miou, r.ours->miou_ci) : "") << " | "
              << (r.paper ? Fixed2(r.paper->miou) : "") << " | "
              << (r.ours && r.paper ? Delta(r.ours->miou, r.paper->miou) : "") << " | `" << r.Runs()
              << "` |\n";
        }
        o << "\n";
        if (t.spec->layout == "classes") {
            o << "Per-class IoU, ours (paper):\n\n";
            o << head;
            for (const int c : order) o << " " << eval::OfficialClassName(classes, c) << " |";
            o << "\n" << rule;
            for (std::size_t i = 0; i < order.size(); ++i) o << "---:|";
            o << "\n";
            for (const ReportRow& r : t.rows) {
                o << "|";
                for (const std::string& c : r.spec->cells) o << " " << c << " |";
                for (const int c : order) {
                    const std::size_t k = static_cast<std::size_t>(c);
                    o << " " << (r.ours ? Cell(r.ours->classes[k], r.ours->class_ci[k]) : "-");
                    if (r.paper && r.paper->has_classes)
                        o << " (" << Fixed2(r.paper->classes[k]) << ")";
                    o << " |";
                }
                o << "\n";
            }
            o << "\n";
        }
    }
    if (!plots.empty()) {
        o << "## Plots\n\n";
        for (const std::string& png : plots) o << "![" << png << "](plots/" << png << ")\n\n";
    }
    return o.str();
}

// --- HTML ---------------------------------------------------------------------------------------

std::string Html(const std::vector<ReportTable>& tables, const std::vector<Finding>& ours,
                 const std::vector<Finding>& paper, const std::vector<Comparison>& comparisons,
                 const Provenance& p, const std::vector<int>& order,
                 const std::vector<std::string>& plots) {
    const ClassTable& classes = io::DefaultClassTable();
    std::ostringstream o;
    o << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>OccNL report: "
      << HtmlEscape(p.profile) << "</title>\n<style>\n"
      << "body{font-family:sans-serif;margin:2em;max-width:110em}"
         "table{border-collapse:collapse;margin:1em 0;font-size:90%}"
         "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
         "td.l,th.l{text-align:left}.paper{color:#777}.warn{background:#fff3cd;padding:1em;"
         "border:1px solid #e0c060}.holds{color:#060}.fails{color:#a00}.open{color:#a60}\n"
      << "</style></head><body>\n";
    o << "<h1>OccNL benchmark report: profile <code>" << HtmlEscape(p.profile) << "</code></h1>\n";
    o << "<p class=\"warn\"><b>These are not the paper's numbers.</b> Profile <code>"
      << HtmlEscape(p.profile) << "</code> (" << HtmlEscape(p.description)
      << "): " << HtmlEscape(p.data_note)
      << ". The paper's numbers (ProtoOcc on SemanticKITTI at 256 x 256 x 32) are shown in grey "
         "for reference.</p>\n<table>\n";
    const auto kv = [&](const std::string& k, const std::string& v) {
        o << "<tr><th class=\"l\">" << k << "</th><td class=\"l\">" << HtmlEscape(v)
          << "</td></tr>\n";
    };
    kv("backbone", p.model);
    kv("grid", p.grid);
    kv("data", p.frames);
    kv("pack", p.packs);
    kv("device", p.devices);
    kv("tool", p.tools);
    kv("runs", Str(p.runs_done, " of ", p.runs_total, " done, ", Fixed2(p.seconds / 60),
                   " min of training"));
    kv("seeds", p.seeds);
    o << "</table>\n<p>" << HtmlEscape(kStatistics)
      << "</p>\n<h2>Findings</h2>\n<table>\n<tr><th class=\"l\">claim</th><th>ours</th>"
         "<th class=\"l\">evidence</th><th>paper</th></tr>\n";
    for (std::size_t i = 0; i < ours.size(); ++i) {
        const char* cls = ours[i].verdict == "holds"                      ? "holds"
                          : ours[i].verdict.rfind("not resolved", 0) == 0 ? "open"
                                                                          : "fails";
        o << "<tr><td class=\"l\">" << HtmlEscape(ours[i].claim) << "</td><td class=\"" << cls
          << "\">" << ours[i].verdict << "</td><td class=\"l\">" << HtmlEscape(ours[i].evidence)
          << "</td><td>" << paper[i].verdict << "</td></tr>\n";
    }
    o << "</table>\n";
    if (!comparisons.empty()) {
        o << "<h2>Paired comparisons</h2>\n<table class=\"comparisons\">\n<tr><th "
             "class=\"l\">setting</th><th class=\"l\">method</th><th class=\"l\">against</th>"
             "<th>seeds</th><th>mIoU diff [95 % CI]</th><th>t</th><th>p</th><th>IoU diff [95 % "
             "CI]</th><th class=\"l\">finding</th></tr>\n";
        for (const Comparison& c : comparisons) {
            std::string tp = TestCells(c.miou);
            const std::size_t bar = tp.find(" | ");
            o << "<tr><td class=\"l\">" << c.setting << "</td><td class=\"l\">" << c.a
              << "</td><td class=\"l\">" << c.b << "</td><td>" << c.seeds.size() << "</td><td>"
              << SignedDiff(c.miou) << "</td><td>" << tp.substr(0, bar) << "</td><td>"
              << tp.substr(bar + 3) << "</td><td>" << SignedDiff(c.iou) << "</td><td class=\"l\">"
              << HtmlEscape(c.finding) << "</td></tr>\n";
        }
        o << "</table>\n";
    }
    for (const ReportTable& t : tables) {
        o << "<h2>Table " << t.spec->table << ": " << HtmlEscape(t.spec->title) << "</h2>\n";
        o << "<table class=\"results\" data-table=\"" << t.spec->table << "\">\n<tr>";
        for (const std::string& c : t.spec->columns)
            o << "<th class=\"l\">" << HtmlEscape(c) << "</th>";
        o << "<th>seeds</th><th>IoU</th><th>mIoU</th>";
        if (t.spec->layout == "classes")
            for (const int c : order) o << "<th>" << eval::OfficialClassName(classes, c) << "</th>";
        o << "<th class=\"l\">runs</th></tr>\n";
        for (const ReportRow& r : t.rows) {
            o << "<tr data-row=\"" << HtmlEscape(r.spec->id) << "\">";
            for (const std::string& c : r.spec->cells)
                o << "<td class=\"l\">" << HtmlEscape(c) << "</td>";
            const auto cell = [&](double ours_v, const Interval& ci, bool have, double paper_v,
                                  bool have_paper) {
                o << "<td>" << (have ? HtmlEscape(Cell(ours_v, ci)) : r.state);
                if (have_paper) o << "<br><span class=\"paper\">" << Fixed2(paper_v) << "</span>";
                o << "</td>";
            };
            const Interval none;
            o << "<td>" << (r.ours ? static_cast<int>(r.ours->samples.size()) : 0) << " of "
              << r.seeds_planned << "</td>";
            cell(r.ours ? r.ours->iou : 0, r.ours ? r.ours->iou_ci : none, r.ours.has_value(),
                 r.paper ? r.paper->iou : 0, r.paper != nullptr);
            cell(r.ours ? r.ours->miou : 0, r.ours ? r.ours->miou_ci : none, r.ours.has_value(),
                 r.paper ? r.paper->miou : 0, r.paper != nullptr);
            if (t.spec->layout == "classes")
                for (const int c : order) {
                    const std::size_t k = static_cast<std::size_t>(c);
                    cell(r.ours ? r.ours->classes[k] : 0, r.ours ? r.ours->class_ci[k] : none,
                         r.ours.has_value(), r.paper ? r.paper->classes[k] : 0,
                         r.paper && r.paper->has_classes);
                }
            o << "<td class=\"l\"><code>" << r.Runs() << "</code></td></tr>\n";
        }
        o << "</table>\n";
    }
    for (const std::string& png : plots)
        o << "<p><img src=\"plots/" << png << "\" alt=\"" << png << "\"></p>\n";
    o << "</body></html>\n";
    return o.str();
}

// --- LaTeX --------------------------------------------------------------------------------------

std::string Latex(const std::vector<ReportTable>& tables, const Provenance& p,
                  const std::vector<int>& order) {
    const ClassTable& classes = io::DefaultClassTable();
    std::ostringstream o;
    o << "% OccNL benchmark report, profile " << p.profile << " (" << p.description << ").\n"
      << "% Not the paper's numbers: " << p.data_note << ".\n% Backbone " << p.model << "; grid "
      << p.grid << "; pack " << p.packs << "; " << p.tools << ".\n"
      << "% Each cell: ours, then the paper's in grey. Needs \\usepackage{booktabs,xcolor}.\n\n";
    for (const ReportTable& t : tables) {
        const bool cls = t.spec->layout == "classes";
        o << "\\begin{table*}[t]\\centering\\small\n\\caption{" << TexEscape(t.spec->title)
          << " (OccNL profile \\texttt{" << TexEscape(p.profile) << "}; paper in grey)}\n";
        o << "\\resizebox{\\linewidth}{!}{\\begin{tabular}{"
          << std::string(t.spec->columns.size(), 'l') << "|cc"
          << (cls ? "|" + std::string(order.size(), 'c') : "") << "}\n\\toprule\n";
        for (const std::string& c : t.spec->columns) o << TexEscape(c) << " & ";
        o << "IoU & mIoU";
        if (cls)
            for (const int c : order)
                o << " & \\rotatebox{90}{" << eval::OfficialClassName(classes, c) << "}";
        o << " \\\\\n\\midrule\n";
        for (const ReportRow& r : t.rows) {
            for (const std::string& c : r.spec->cells) o << TexEscape(c) << " & ";
            const auto cell = [&](double v, const Interval& ci, bool have, double pv, bool have_p) {
                o << (have ? (ci.has_interval ? Fixed2(v) + " $\\pm$ " + Fixed2(ci.half_width)
                                              : Fixed2(v))
                           : "--");
                if (have_p) o << " {\\color{gray}" << Fixed2(pv) << "}";
            };
            const Interval none;
            cell(r.ours ? r.ours->iou : 0, r.ours ? r.ours->iou_ci : none, r.ours.has_value(),
                 r.paper ? r.paper->iou : 0, r.paper != nullptr);
            o << " & ";
            cell(r.ours ? r.ours->miou : 0, r.ours ? r.ours->miou_ci : none, r.ours.has_value(),
                 r.paper ? r.paper->miou : 0, r.paper != nullptr);
            if (cls)
                for (const int c : order) {
                    const std::size_t k = static_cast<std::size_t>(c);
                    o << " & ";
                    cell(r.ours ? r.ours->classes[k] : 0, r.ours ? r.ours->class_ci[k] : none,
                         r.ours.has_value(), r.paper ? r.paper->classes[k] : 0,
                         r.paper && r.paper->has_classes);
                }
            o << " \\\\\n";
        }
        o << "\\bottomrule\n\\end{tabular}}\n\\end{table*}\n\n";
    }
    return o.str();
}

// --- Plots --------------------------------------------------------------------------------------

std::vector<std::string> Plots(const fs::path& dir, const NumbersOf& ours, const NumbersOf& paper,
                               const std::vector<int>& order) {
    std::vector<std::string> made;
    io::MakeDirectories(dir);
    const std::vector<std::pair<std::string, std::string>> methods = {
        {"agce", "AGCE"}, {"anl", "ANL"},   {"jal", "JAL"},
        {"vbl", "VBL"},   {"sntd", "SNTD"}, {"dpr-occ", "DPR-Occ"}};
    for (const bool miou : {true, false}) {
        std::vector<viz::LineSeries> series;
        for (const NumbersOf* src : {&ours, &paper}) {
            const bool is_paper = src == &paper;
            viz::LineSeries base{
                std::string("base") + (is_paper ? " (paper)" : ""), {}, {}, is_paper, 0};
            for (const int r : {0, 20, 50, 70, 90})
                if (const RowNumbers* n = (*src)("I", "asym-" + std::to_string(r))) {
                    base.x.push_back(r);
                    base.y.push_back(miou ? n->miou : n->iou);
                }
            if (!base.x.empty()) series.push_back(base);
            int colour = 1;
            for (const auto& [m, label] : methods) {
                viz::LineSeries s{label + (is_paper ? " (paper)" : ""), {}, {}, is_paper, colour++};
                for (const int r : {50, 70, 90})
                    if (const RowNumbers* n = (*src)("II", "asym-" + std::to_string(r) + "/" + m)) {
                        s.x.push_back(r);
                        s.y.push_back(miou ? n->miou : n->iou);
                    }
                if (!s.x.empty()) series.push_back(s);
            }
        }
        const std::string name = miou ? "miou-vs-noise.png" : "iou-vs-noise.png";
        // Ours only when we have any; the paper's dashed for reference.
        if (series.empty()) continue;
        viz::PlotLines(series, "asymmetric noise rate (%)", miou ? "mIoU (%)" : "IoU (%)",
                       std::string(miou ? "mIoU" : "IoU") +
                           " against the noise rate (solid: ours, dashed: paper)",
                       dir / name);
        made.push_back(name);
    }
    std::vector<std::string> names, groups;
    std::vector<std::vector<double>> values;
    const ClassTable& classes = io::DefaultClassTable();
    for (const int c : order) groups.push_back(eval::OfficialClassName(classes, c));
    for (const auto& [m, label] : methods) {
        const RowNumbers* n = ours("II", "asym-90/" + m);
        if (n == nullptr) continue;
        names.push_back(label);
        std::vector<double> v;
        for (const int c : order) v.push_back(n->classes[static_cast<std::size_t>(c)]);
        values.push_back(v);
    }
    if (!names.empty()) {
        viz::PlotGroupedBars(groups, names, values, "IoU (%)",
                             "Per-class IoU at 90 % asymmetric noise (ours)",
                             dir / "classes-at-90.png");
        made.push_back("classes-at-90.png");
    }
    return made;
}

}  // namespace

RowNumbers Summarize(std::vector<std::uint64_t> seeds, std::vector<RowSample> samples,
                     bool has_classes) {
    RowNumbers n;
    std::vector<double> iou, miou;
    std::array<std::vector<double>, 20> cls;
    for (const RowSample& x : samples) {
        iou.push_back(x.iou);
        miou.push_back(x.miou);
        for (std::size_t c = 0; c < 20; ++c) cls[c].push_back(x.classes[c]);
    }
    n.iou_ci = MeanInterval(iou);
    n.miou_ci = MeanInterval(miou);
    n.iou = n.iou_ci.mean;
    n.miou = n.miou_ci.mean;
    for (std::size_t c = 0; c < 20; ++c) {
        n.class_ci[c] = MeanInterval(cls[c]);
        n.classes[c] = n.class_ci[c].mean;
    }
    n.has_classes = has_classes;
    n.seeds = std::move(seeds);
    n.samples = std::move(samples);
    return n;
}

std::map<std::string, std::map<std::string, RowNumbers>> PaperNumbers(const Reference& ref) {
    const std::vector<int> order = PaperOrder(ref);
    std::map<std::string, std::map<std::string, RowNumbers>> out;
    for (const auto& [table, rows] : ref.tables) {
        for (const auto& [id, r] : rows) {
            RowSample x;
            x.iou = r.iou;
            x.miou = r.miou;
            x.classes.fill(NAN);
            for (std::size_t i = 0; i < r.classes.size(); ++i)
                x.classes[static_cast<std::size_t>(order[i])] = r.classes[i];
            out[table][id] = Summarize({}, {x}, !r.classes.empty());
        }
    }
    return out;
}

namespace {

using Table2 = std::map<std::string, std::map<std::string, RowNumbers>>;

// The results directory's profile, description and data note (from the profile file for results
// made before the marker recorded them).
std::map<std::string, std::string> ResultsInfo(const fs::path& results) {
    const std::string profile_name = ResultsProfile(results);
    if (profile_name.empty())
        Fail(results.string(), ": not an occnl-bench results directory (no occnl-bench.json)");
    std::map<std::string, std::string> info = ResultsProfileInfo(results);
    if (info["description"].empty() && info["data_note"].empty()) {
        try {
            const Profile p =
                LoadProfile(info["profile_file"].empty() ? info["profile"] : info["profile_file"]);
            info["description"] = p.description;
            info["data_note"] = p.data_note;
        } catch (const Error&) {
            info["data_note"] = "(the profile's data note was not recorded)";
        }
    }
    return info;
}

// What the runs have in common or not, gathered over every row (the provenance block).
struct RunSets {
    std::set<std::string> models, grids, frames, devices, tools, packs, runs_seen, runs_done;
    std::set<int> seed_counts;
    double seconds = 0;

    // One done run: its device, tools, pack, and its model, grid and frames from train/log.json.
    void Add(const fs::path& results, const std::string& id, const RunResult& res) {
        if (runs_done.insert(id).second) seconds += res.seconds;
        devices.insert(Str(res.device, ", threads per run: ", res.threads));
        tools.insert(Str("occnl ", res.tool_version, " (", res.tool_commit, ")"));
        packs.insert(res.pack_id);
        const json log = json::parse(io::ReadText(RunDir(results, id) / "train" / "log.json"));
        const json& g = log.at("grid");
        models.insert(Str(log.at("model").get<std::string>(), ", ",
                          log.at("parameters").get<long long>(), " parameters"));
        grids.insert(
            Str(g.at("dims")[0].get<int>(), " x ", g.at("dims")[1].get<int>(), " x ",
                g.at("dims")[2].get<int>(), " at ", Fixed2(g.at("voxel_size").get<double>()),
                " m (pack grid / ", g.at("downsample").get<int>(), ", labels coarsened by ",
                g.at("label_downscale").get<std::string>(), "'s rule); scored at the pack grid"));
        frames.insert(Str(log.at("train_frames").get<int>(), " training frames, ",
                          log.at("valid_frames").get<int>(), " valid frames (refined labels)"));
    }
};

json IntervalJson(const Interval& i) {
    return json{{"mean", i.mean},
                {"n", i.n},
                {"sd", i.has_interval ? json(i.sd) : json(nullptr)},
                {"half_width", i.has_interval ? json(i.half_width) : json(nullptr)}};
}

// A row's numbers in report.json; ours carry their seeds and intervals.
json NumbersJson(const RowNumbers& n, bool with_intervals) {
    json c = json::object(), ci = json::object();
    for (int k = 1; k < 20; ++k) {
        const std::size_t u = static_cast<std::size_t>(k);
        const std::string name = eval::OfficialClassName(io::DefaultClassTable(), k);
        if (std::isfinite(n.classes[u])) c[name] = n.classes[u];
        if (with_intervals) ci[name] = IntervalJson(n.class_ci[u]);
    }
    json j = {{"iou", n.iou}, {"miou", n.miou}, {"classes", c}};
    if (with_intervals) {
        j["seeds"] = n.seeds;
        j["iou_interval"] = IntervalJson(n.iou_ci);
        j["miou_interval"] = IntervalJson(n.miou_ci);
        j["class_intervals"] = ci;
    }
    return j;
}

// One planned row of a table: its done seeds summarised, the state of the others, the paper's
// numbers beside it; `jr` is its entry in report.json.
ReportRow CollectRow(const fs::path& results, const std::string& table, const RowSpec& r,
                     const std::vector<std::string>& ids, const Table2& paper, RunSets& sets,
                     json& jr) {
    ReportRow row;
    row.spec = &r;
    row.run_ids = ids;
    row.seeds_planned = static_cast<int>(ids.size());
    std::vector<std::uint64_t> seeds;
    std::vector<RowSample> samples;
    std::map<std::string, int> not_done;
    json per_seed = json::array();
    for (const std::string& id : ids) {
        sets.runs_seen.insert(id);
        const auto res = LoadResult(results, id);
        if (!res) {
            // The run rows.json names is the plan's own: never stale.
            ++not_done[StateName(StateOfRun(results, id))];
            continue;
        }
        seeds.push_back(res->seed);
        samples.push_back(SampleOf(*res));
        per_seed.push_back({{"seed", res->seed},
                            {"run_id", id},
                            {"iou", res->iou},
                            {"miou", res->miou},
                            {"class_iou", res->classes}});
        sets.Add(results, id, *res);
    }
    if (!samples.empty()) {
        row.ours = Summarize(seeds, samples, true);
        sets.seed_counts.insert(static_cast<int>(samples.size()));
    }
    if (not_done.empty()) {
        row.state = "done";
    } else {
        for (const auto& [state, count] : not_done)
            row.state +=
                (row.state.empty() ? "" : ", ") + (ids.size() > 1 ? Str(count, " ", state) : state);
    }
    const auto pt = paper.find(table);
    if (pt != paper.end()) {
        const auto pr = pt->second.find(r.id);
        if (pr != pt->second.end()) row.paper = &pr->second;
    }
    jr = {{"id", r.id}, {"cells", r.cells}, {"run_ids", row.run_ids}, {"state", row.state}};
    if (row.ours) {
        jr["ours"] = NumbersJson(*row.ours, true);
        jr["ours"]["per_seed"] = per_seed;
    }
    if (row.paper) jr["paper"] = NumbersJson(*row.paper, false);
    return row;
}

// Every table's planned rows, with our numbers per (table, row) and report.json's "tables".
struct Collected {
    std::vector<ReportTable> tables;
    Table2 ours;
    json jtables = json::object();
    RunSets sets;
};

Collected CollectTables(const fs::path& results, const std::vector<TableSpec>& specs,
                        const Table2& paper) {
    const RowIndex index = LoadRowIndex(results);
    Collected c;
    for (const TableSpec& t : specs) {
        ReportTable rt;
        rt.spec = &t;
        json jrows = json::array();
        for (const RowSpec& r : t.rows) {
            const std::vector<std::string> ids = RowRunIds(index, t.table + "/" + r.id);
            if (ids.empty()) continue;
            json jr;
            ReportRow row = CollectRow(results, t.table, r, ids, paper, c.sets, jr);
            if (row.ours) c.ours[t.table][r.id] = *row.ours;
            jrows.push_back(jr);
            rt.rows.push_back(std::move(row));
        }
        if (!rt.rows.empty()) {
            c.jtables[t.table] = {{"title", t.title}, {"rows", jrows}};
            c.tables.push_back(std::move(rt));
        }
    }
    return c;
}

Provenance MakeProvenance(const std::map<std::string, std::string>& info, const RunSets& s) {
    Provenance p;
    p.profile = info.at("profile");
    p.description = info.at("description");
    p.data_note = info.at("data_note");
    p.seconds = s.seconds;
    p.runs_total = static_cast<int>(s.runs_seen.size());
    p.runs_done = static_cast<int>(s.runs_done.size());
    p.model = JoinSet(s.models);
    p.grid = JoinSet(s.grids);
    p.frames = JoinSet(s.frames);
    p.devices = JoinSet(s.devices);
    p.tools = JoinSet(s.tools) + "; report by occnl-bench " + Version() + " (" + GitCommit() +
              "), " + UtcNow();
    p.packs = JoinSet(s.packs);
    p.seeds = s.seed_counts.empty() ? "none done"
              : s.seed_counts.size() == 1
                  ? Str(*s.seed_counts.begin(), " per row")
                  : Str(*s.seed_counts.begin(), " to ", *s.seed_counts.rbegin(), " per row");
    return p;
}

NumbersOf LookupIn(const Table2& m) {
    return [&m](const std::string& table, const std::string& row) -> const RowNumbers* {
        const auto t = m.find(table);
        if (t == m.end()) return nullptr;
        const auto r = t->second.find(row);
        return r == t->second.end() ? nullptr : &r->second;
    };
}

// What report.json says beyond the tables: the paired comparisons and the findings.
json ComparisonsJson(const std::vector<Comparison>& comparisons) {
    const auto test = [](const PairedTest& t) {
        const Interval& d = t.difference;
        return json{{"mean_difference", d.mean},
                    {"half_width", d.has_interval ? json(d.half_width) : json(nullptr)},
                    {"t", std::isfinite(t.t) ? json(t.t) : json(nullptr)},
                    {"p", std::isfinite(t.p) ? json(t.p) : json(nullptr)}};
    };
    json jc = json::array();
    for (const Comparison& c : comparisons)
        jc.push_back({{"setting", c.setting},
                      {"a", c.a},
                      {"b", c.b},
                      {"seeds", c.seeds},
                      {"miou", test(c.miou)},
                      {"iou", test(c.iou)},
                      {"finding", c.finding}});
    return jc;
}

json FindingsJson(const std::vector<Finding>& ours, const std::vector<Finding>& paper) {
    json jf = json::array();
    for (std::size_t i = 0; i < ours.size(); ++i)
        jf.push_back({{"claim", ours[i].claim},
                      {"ours", ours[i].verdict},
                      {"evidence", ours[i].evidence},
                      {"paper", paper[i].verdict}});
    return jf;
}

std::string ReportJson(const Provenance& p, const json& findings, const json& comparisons,
                       const json& tables) {
    return json{{"format", kReportFormat},
                {"profile", p.profile},
                {"provenance",
                 {{"backbone", p.model},
                  {"grid", p.grid},
                  {"data", p.frames},
                  {"data_note", p.data_note},
                  {"pack", p.packs},
                  {"device", p.devices},
                  {"tool", p.tools},
                  {"seeds", p.seeds},
                  {"runs_done", p.runs_done},
                  {"runs_total", p.runs_total},
                  {"training_seconds", p.seconds}}},
                {"findings", findings},
                {"statistics", kStatistics},
                {"comparisons", comparisons},
                {"tables", tables}}
               .dump(1) +
           "\n";
}

// `out` may be new or an earlier report of occnl-bench (replaced with --force); nothing else.
void CheckReportOutput(const fs::path& out, bool force) {
    std::error_code ec;
    if (!fs::exists(out, ec)) return;
    const bool ours_before =
        fs::exists(out / "report.json", ec) &&
        json::parse(io::ReadText(out / "report.json")).value("format", "") == kReportFormat;
    if (!ours_before)
        Fail(out.string(), ": exists and is not an occnl-bench report; choose another --out");
    if (!force) Fail(out.string(), ": holds an earlier report (--force replaces it)");
}

}  // namespace

void WriteReport(const fs::path& results, const fs::path& out, bool force) {
    const std::map<std::string, std::string> info = ResultsInfo(results);
    std::error_code ec;
    if (!fs::exists(results / "rows.json", ec)) Fail(results.string(), ": no rows have run yet");
    viz::LoadVizPlugin();  // the report's plots: fail before writing anything
    const Reference ref = LoadPaperReference();
    const Table2 paper = PaperNumbers(ref);
    const std::vector<int> order = PaperOrder(ref);
    const std::vector<TableSpec> specs = LoadTables();

    const Collected c = CollectTables(results, specs, paper);
    if (c.tables.empty()) Fail(results.string(), ": no table rows recorded");
    const Provenance p = MakeProvenance(info, c.sets);
    const NumbersOf ours_of = LookupIn(c.ours), paper_of = LookupIn(paper);
    const std::vector<Finding> f_ours = CheckFindings(ours_of, Decide::kInterval);
    const std::vector<Finding> f_paper = CheckFindings(paper_of, Decide::kPoint);
    const std::vector<Comparison> comparisons = PairedComparisons(ours_of);

    CheckReportOutput(out, force);
    // Staged and renamed into place whole (io/OutputDir), replacing only an earlier report.
    static const io::OutputKind kReport{"occnl-bench report",
                                        "report.json",
                                        {},
                                        {"report.md", "report.html", "report.tex", "plots"}};
    io::StagedOutput staged(out, kReport, {}, true);
    const fs::path tmp = staged.Dir();
    const std::vector<std::string> plots = Plots(tmp / "plots", ours_of, paper_of, order);
    io::WriteAtomic(tmp / "report.md",
                    Markdown(c.tables, f_ours, f_paper, comparisons, p, order, plots));
    io::WriteAtomic(tmp / "report.html",
                    Html(c.tables, f_ours, f_paper, comparisons, p, order, plots));
    io::WriteAtomic(tmp / "report.tex", Latex(c.tables, p, order));
    io::WriteAtomic(tmp / "report.json", ReportJson(p, FindingsJson(f_ours, f_paper),
                                                    ComparisonsJson(comparisons), c.jtables));
    staged.Commit();
    std::printf("report: %s/report.{md,html,tex,json}, plots/ (%d of %d runs done)\n", out.c_str(),
                p.runs_done, p.runs_total);
    for (const Finding& f : f_ours) std::printf("  %-14s %s\n", f.verdict.c_str(), f.claim.c_str());
}

}  // namespace occ::bench
