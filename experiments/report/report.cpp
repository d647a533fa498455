#include "experiments/report/report.hpp"

#include <cmark-gfm-core-extensions.h>
#include <cmark-gfm.h>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/chi2.hpp"
#include "core/error.hpp"
#include "core/escape.hpp"
#include "core/input.hpp"
#include "experiments/episode/episode.hpp"
#include "experiments/results/episode_store.hpp"
#include "experiments/spec/spec.hpp"
#include "experiments/results/integrity.hpp"
#include "experiments/report/figures.hpp"
#include "experiments/analysis/format.hpp"

namespace fs = std::filesystem;

namespace foresight::experiments {

namespace {
const char* kStyle = R"css(
body{font-family:sans-serif;margin:1.5em auto;max-width:1400px;color:#222;padding:0 1em}
h1{margin-bottom:0}.meta{color:#666;margin-top:.2em}
table{border-collapse:collapse;margin:.5em 0 1em;font-size:13px}
td,th{border:1px solid #ccc;padding:3px 7px;text-align:right}th{background:#f2f2f2}
td:first-child,th:first-child{text-align:left}
.charts{display:flex;flex-wrap:wrap;gap:8px}figure{margin:0;border:1px solid #eee;max-width:100%}
figcaption{font-size:12px;color:#444;padding:2px 6px 6px;max-width:560px}figcaption code{font-size:11px}
figure svg{max-width:100%;height:auto}
#panels{display:flex;flex-wrap:wrap;gap:10px}.panel{border:1px solid #ddd;padding:4px}
.panel h3{margin:2px 0;font-size:14px}.panel .state{font-size:12px;color:#444;height:1.3em}
.controls{margin:.5em 0}#status{display:none}#status[data-state=js-error]{display:block;color:#b00}
)css";

const char* kViewerScript = R"js(
(function(){
'use strict';
var data=JSON.parse(document.getElementById('episodes').textContent);
var status=document.getElementById('status');
var colors=['#0072b2','#d55e00','#009e73','#cc79a7','#e69f00','#56b4e9','#f0e442','#000000'];
var NS='http://www.w3.org/2000/svg';
var cur=0,tick=0,timer=null,maxTick=0,panels=[];
function el(tag,attrs){var e=document.createElementNS(NS,tag);for(var k in attrs)e.setAttribute(k,attrs[k]);return e;}
function frameAt(ep,t){var ts=ep.ticks;if(!ts.length)return null;if(t>=ts.length)return null;return ts[t];}
function planAt(ep,t){ // the plan being followed at tick t: the last replanned plan, advanced
  for(var k=Math.min(t,ep.ticks.length-1);k>=0;--k){var f=ep.ticks[k];
    if(f.p!==undefined){var off=2*(t-k);return f.p.length>off+2?f.p.slice(off):[];}}
  return [];}
function build(){
  var box=document.getElementById('panels');box.innerHTML='';panels=[];
  var e=data[cur];maxTick=0;
  e.methods.forEach(function(ep,mi){maxTick=Math.max(maxTick,ep.ticks.length);});
  var W=e.methods[0].width,H=e.methods[0].height;
  var cell=Math.max(2,Math.min(14,Math.floor(Math.min(620/W,520/H,1400/(e.methods.length*W)))));
  e.methods.forEach(function(ep,mi){
    var div=document.createElement('div');div.className='panel';
    var h=document.createElement('h3');h.textContent=ep.method;h.style.color=colors[mi%colors.length];div.appendChild(h);
    var st=document.createElement('div');st.className='state';div.appendChild(st);
    var svg=el('svg',{width:W*cell,height:H*cell,viewBox:'-0.5 -0.5 '+W+' '+H});
    svg.appendChild(el('rect',{x:-0.5,y:-0.5,width:W,height:H,fill:'#ffffff',stroke:'#999','stroke-width':0.1}));
    var d='';ep['static'].forEach(function(i){var x=i%W,y=(i-x)/W;d+='M'+(x-0.5)+' '+(y-0.5)+'h1v1h-1z';});
    svg.appendChild(el('path',{d:d,fill:'#777777'}));
    var g=el('g',{});svg.appendChild(g);
    svg.appendChild(el('rect',{x:ep.goal[0]-0.45,y:ep.goal[1]-0.45,width:0.9,height:0.9,fill:'none',stroke:'#c00','stroke-width':0.25}));
    div.appendChild(svg);box.appendChild(div);panels.push({ep:ep,g:g,st:st,color:colors[mi%colors.length],cell:cell});
  });
  var sl=document.getElementById('slider');sl.max=Math.max(0,maxTick);sl.value=0;tick=0;draw();
}
function draw(){
  panels.forEach(function(p){
    var ep=p.ep,f=frameAt(ep,tick),W=ep.width,s='';
    var last=!f, fr=f||ep.last;
    if(f&&f.b){for(var i=0;i<f.b.length;i+=2){var c=f.b[i],k=f.b[i+1],x=c%W,y=(c-x)/W;
      var a=0.55*(1-k/(ep.horizon+1))+0.1;
      s+='<rect x="'+(x-0.5)+'" y="'+(y-0.5)+'" width="1" height="1" fill="#f5a623" fill-opacity="'+a.toFixed(2)+'"/>';}}
    var track='';var upto=Math.min(tick,ep.ticks.length-1);
    for(var t=0;t<=upto;++t){var r=ep.ticks[t].r;track+=(t?' ':'')+r[0]+','+r[1];}
    if(last)track+=' '+ep.last.r[0]+','+ep.last.r[1];
    s+='<polyline points="'+track+'" fill="none" stroke="'+p.color+'" stroke-width="0.18" stroke-opacity="0.5"/>';
    if(f){var pl=planAt(ep,tick),pts='';for(var j=0;j<pl.length;j+=2)pts+=pl[j]+','+pl[j+1]+' ';
      if(pts)s+='<polyline points="'+pts+'" fill="none" stroke="'+p.color+'" stroke-width="0.3" stroke-dasharray="0.6 0.3"/>';}
    if(f&&f.e){f.e.forEach(function(e){if(!e)return;
      s+='<ellipse cx="0" cy="0" rx="'+Math.max(e[2],0.05)+'" ry="'+Math.max(e[3],0.05)+'" transform="translate('+e[0]+' '+e[1]+') rotate('+e[4]+')" fill="#0072b2" fill-opacity="0.12" stroke="#0072b2" stroke-width="0.08"/>';
      s+='<circle cx="'+e[0]+'" cy="'+e[1]+'" r="0.18" fill="#0072b2"/>';});}
    if(f&&f.z){for(var m=0;m<f.z.length;m+=3){var zx=f.z[m+1],zy=f.z[m+2];
      s+='<path d="M'+(zx-0.25)+' '+zy+'h0.5M'+zx+' '+(zy-0.25)+'v0.5" stroke="#333" stroke-width="0.08"/>';}}
    var o=fr.o;for(var q=0;q<o.length;q+=2)s+='<circle cx="'+o[q]+'" cy="'+o[q+1]+'" r="0.35" fill="#e0301e"/>';
    var rr=fr.r;s+='<rect x="'+(rr[0]-0.4)+'" y="'+(rr[1]-0.4)+'" width="0.8" height="0.8" fill="#2ca02c" stroke="#000" stroke-width="0.08"/>';
    var res=ep.result,txt;
    if(last){if(res.success)txt='reached the goal at tick '+res.ticks+', path length '+(+res.path_length).toFixed(1);
      else{txt=res.failure+' at tick '+res.ticks;
        s+='<path d="M'+(rr[0]-1)+' '+(rr[1]-1)+'L'+(rr[0]+1)+' '+(rr[1]+1)+'M'+(rr[0]+1)+' '+(rr[1]-1)+'L'+(rr[0]-1)+' '+(rr[1]+1)+'" stroke="#d00" stroke-width="0.35"/>';}}
    else txt='tick '+f.t+(f.s?' · replanned: '+f.s:'')+(res.success?'':' · fails ('+res.failure+') at tick '+res.ticks);
    p.st.textContent=txt;p.g.innerHTML=s;
  });
  var st=data[cur].stride||1;
  document.getElementById('tick').textContent=(st>1?'frame '+tick+' (tick '+tick*st+', every '+st+'th tick kept)':'tick '+tick)+' / '+maxTick*st;
  document.getElementById('slider').value=tick;
}
function step(d){tick=Math.max(0,Math.min(maxTick,tick+d));draw();}
function play(){var b=document.getElementById('play');
  if(timer){clearInterval(timer);timer=null;b.textContent='play';return;}
  if(tick>=maxTick)tick=0;b.textContent='pause';
  timer=setInterval(function(){if(tick>=maxTick){play();return;}step(1);},120);}
if(data.length){
  var sel=document.getElementById('ep');
  data.forEach(function(e,i){var o=document.createElement('option');o.value=i;
    var fails=e.methods.filter(function(m){return !m.result.success;}).map(function(m){return m.method;});
    o.textContent=e.label+' · trial '+e.trial+(e.stride>1?' · thinned':'')+(fails.length?' (fails: '+fails.join(', ')+')':'');sel.appendChild(o);});
  var pick=/ep=(\d+)/.exec(location.hash+location.search);  // #ep=I opens recorded trial I
  if(pick){cur=Math.min(+pick[1],data.length-1);sel.value=cur;}
  sel.onchange=function(){cur=+sel.value;build();};
  document.getElementById('play').onclick=play;
  document.getElementById('back').onclick=function(){step(-1);};
  document.getElementById('fwd').onclick=function(){step(1);};
  document.getElementById('slider').oninput=function(){tick=+this.value;draw();};
  build();
}
var m=/selftest=(\d+)/.exec(location.hash+location.search);
if(m){var n=+m[1];for(var i=0;i<n;++i)step(1);
  var out=document.createElement('div');out.id='selftest';out.textContent='selftest tick='+tick+' of '+maxTick;document.body.appendChild(out);}
if(status.getAttribute('data-state')!=='js-error')status.setAttribute('data-state','drawn');
})();
)js";

std::string slurp(const fs::path& p) { return read_input_file(p.string(), kMaxJsonFileBytes); }

double num(const json& g, const std::string& key) {
  if (!g.is_object() || !g.contains(key)) return std::nan("");
  const json& v = g[key];
  return v.is_number() ? v.get<double>() : std::nan("");
}

std::string fmt(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  char b[64];
  if (std::fabs(v) >= 1e6) std::snprintf(b, sizeof b, "%.2e", v);
  else std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

// Markdown of summary.md as HTML: cmark-gfm (GitHub's CommonMark with its
// table extension; raw HTML in the text is not passed through).
std::string markdown_html(const std::string& md) {
  cmark_gfm_core_extensions_ensure_registered();
  cmark_parser* parser = cmark_parser_new(CMARK_OPT_DEFAULT);
  if (cmark_syntax_extension* table = cmark_find_syntax_extension("table"))
    cmark_parser_attach_syntax_extension(parser, table);
  cmark_parser_feed(parser, md.data(), md.size());
  cmark_node* doc = cmark_parser_finish(parser);
  char* html = cmark_render_html(doc, CMARK_OPT_DEFAULT, cmark_parser_get_syntax_extensions(parser));
  std::string out = html ? html : "";
  std::free(html);
  cmark_node_free(doc);
  cmark_parser_free(parser);
  return out;
}

std::string stars(double p) {
  if (!std::isfinite(p)) return "";
  return p < 0.001 ? "***" : p < 0.01 ? "**" : p < 0.05 ? "*" : "";
}

// The paired comparisons of summary.json ("comparisons"), when present.
std::string comparisons_html(const json& s) {
  if (!s.contains("comparisons") || !s["comparisons"].is_array() || s["comparisons"].empty()) return "";
  std::map<int, std::string> labels;
  if (s.contains("configs"))
    for (const auto& c : s["configs"]) labels[c.value("index", 0)] = c.value("label", "");
  std::string h = "<h2>Paired comparisons</h2>\n<p>Per configuration, method a against method b on the same "
                  "trials: failures (McNemar: trials only a failed, only b failed; odds ratio), planning time "
                  "per call and path length (Wilcoxon signed-rank: median of a − b, rank-biserial correlation). "
                  "p-values Holm-adjusted; * p<0.05, ** p<0.01, *** p<0.001.</p>\n<table><tr><th>configuration</th>"
                  "<th>a</th><th>b</th><th>failures a only / b only</th><th>odds ratio</th><th>p (Holm)</th>"
                  "<th>planning time per call, median a−b</th><th>r</th><th>p (Holm)</th><th>path length median a−b</th>"
                  "<th>r</th><th>p (Holm)</th></tr>\n";
  for (const auto& c : s["comparisons"]) {
    const int ci = c.value("config", 0);
    const json f = c.value("failure", json::object()), t = c.value("planning_time_ms", json::object()),
               l = c.value("path_length", json::object());
    auto p = [&](const json& g) { return xml_escape(p_value(num(g, "p_holm"))) + " " + stars(num(g, "p_holm")); };
    h += "<tr><td>" + xml_escape(labels.count(ci) ? labels[ci] : std::to_string(ci)) + "</td><td>" +
         xml_escape(c.value("a", "")) + "</td><td>" + xml_escape(c.value("b", "")) + "</td><td>" +
         fmt(num(f, "a_only"), 0) + " / " + fmt(num(f, "b_only"), 0) + "</td><td>" + fmt(num(f, "odds_ratio"), 2) +
         "</td><td>" + p(f) + "</td><td>" + duration_ms(num(t, "median_diff")) + "</td><td>" +
         fmt(num(t, "rank_biserial"), 2) + "</td><td>" + p(t) + "</td><td>" + fmt(num(l, "median_diff"), 2) +
         "</td><td>" + fmt(num(l, "rank_biserial"), 2) + "</td><td>" + p(l) + "</td></tr>\n";
  }
  return h + "</table>\n";
}

// The figures of report_figures(), under their sections, each with its
// caption and the command that writes it alone.
std::string figures_html(const std::string& dir) {
  std::string h, section;
  bool open = false;
  for (const auto& f : report_figures(dir)) {
    if (f.section != section) {
      if (open) h += "</div>\n";
      section = f.section;
      h += "<h2>" + xml_escape(section) + "</h2>\n<div class=\"charts\">";
      open = true;
    }
    h += "<figure id=\"fig-" + xml_escape(f.name) + "\">" + svg_drawing(f.size, f.draw) + "<figcaption>" +
         xml_escape(f.caption) + " <code>foresight plot DIR --figure " + xml_escape(f.name) +
         " --out " + xml_escape(f.name) + ".pdf</code></figcaption></figure>";
  }
  if (open) h += "</div>\n";
  return h;
}

// Keeps every `stride`-th tick of a viewer episode, each with the plan followed
// then (its "p"), without measurements.
void thin(json& ep, size_t stride) {
  json kept = json::array(), plan = json::array();
  size_t since = 0;
  const json& ticks = ep["ticks"];
  for (size_t i = 0; i < ticks.size(); ++i) {
    const json& t = ticks[i];
    if (t.contains("p")) {
      plan = t["p"];
      since = 0;
    } else {
      ++since;
    }
    if (i % stride != 0) continue;
    json k = t;
    k.erase("z");
    json cur = json::array();
    for (size_t j = 2 * since; j < plan.size(); ++j) cur.push_back(plan[j]);
    k["p"] = cur.size() > 2 ? cur : json::array();
    kept.push_back(std::move(k));
  }
  ep["ticks"] = std::move(kept);
}

// Recorded episodes of results.db, ready for the viewer, within the byte budget:
// trial 0 of every configuration first, then trial 1, ...; a trial larger than
// its share of the budget (budget / max(3, configurations)) keeps every k-th
// tick; trials beyond the budget are left out (and not even decompressed).
json inline_episodes(const fs::path& db, const json& summary, const ReportOptions& o, ReportInfo& info) {
  json out = json::array();
  if (!fs::exists(db)) return out;
  check_integrity(db.string());
  const auto keys = list_episodes(db.string());
  std::map<std::pair<int, int>, std::vector<EpisodeKey>> trials;  // (trial, config) -> methods
  std::set<int> with_episodes;
  for (const auto& k : keys) {
    trials[{k.trial, k.config}].push_back(k);
    with_episodes.insert(k.config);
  }
  std::vector<std::string> methods, configs;
  for (const auto& m : summary.value("methods", json::array())) methods.push_back(m.get<std::string>());
  for (const auto& c : summary.value("configs", json::array())) configs.push_back(c.value("label", ""));
  const size_t share = o.episode_budget_bytes / std::max<size_t>(3, with_episodes.size());
  size_t bytes = 0;
  for (const auto& [tc, ks] : trials) {
    if (bytes + 4096 > o.episode_budget_bytes) {
      info.episodes_left_out += static_cast<int>(ks.size());
      continue;
    }
    const int config = tc.second;
    json entry = {{"config", config}, {"trial", tc.first},
                  {"label", config < static_cast<int>(configs.size()) ? configs[static_cast<size_t>(config)] : ""},
                  {"methods", json::array()}};
    for (const auto& k : ks) {
      auto e = load_episode(db.string(), k);
      if (!e) continue;
      json v = viewer_episode(*e);
      v["method"] = k.method < static_cast<int>(methods.size()) ? methods[static_cast<size_t>(k.method)]
                                                                : std::to_string(k.method);
      entry["methods"].push_back(std::move(v));
    }
    size_t size = entry.dump().size();
    entry["stride"] = 1;
    if (size > share) {
      const size_t stride = (size + share - 1) / share;
      for (auto& m : entry["methods"]) thin(m, stride);
      entry["stride"] = stride;
      size = entry.dump().size();
    }
    if (bytes + size > o.episode_budget_bytes) {
      info.episodes_left_out += static_cast<int>(ks.size());
      continue;
    }
    bytes += size;
    info.episodes_inlined += static_cast<int>(ks.size());
    out.push_back(std::move(entry));
  }
  std::sort(out.begin(), out.end(), [](const json& a, const json& b) {
    return std::pair(a["config"].get<int>(), a["trial"].get<int>()) < std::pair(b["config"].get<int>(), b["trial"].get<int>());
  });
  return out;
}


}  // namespace

json viewer_episode(const json& episode) {
  json v = episode;
  for (auto& t : v["ticks"]) {
    if (!t.contains("e")) continue;
    for (auto& e : t["e"]) {
      if (!e.is_array() || e.size() != 5 || !e[2].is_number() || !e[3].is_number() || !e[4].is_number()) continue;
      const Ellipse el = covariance_ellipse(e[2].get<double>(), e[3].get<double>(), e[4].get<double>(), 0.95);
      e = {e[0], e[1], std::round(el.a * 100) / 100, std::round(el.b * 100) / 100,
           std::round(el.angle * 180.0 / M_PI * 10) / 10};
    }
  }
  return v;
}

namespace {
std::string build_report(const std::string& dir, const ReportOptions& options, ReportInfo* info_out);
}  // namespace

// A summary.json with a value of an unexpected type (a string where a number
// is) is bad input: one line naming the file, exit 2.
std::string make_report(const std::string& dir, const ReportOptions& options, ReportInfo* info_out) {
  try {
    return build_report(dir, options, info_out);
  } catch (const json::exception& e) {
    std::string what = e.what();
    if (auto q = what.find("] "); q != std::string::npos) what = what.substr(q + 2);
    throw InputError((fs::path(dir) / "summary.json").string(), "not a summary foresight wrote: " + excerpt(what, 120));
  }
}

namespace {
std::string build_report(const std::string& dir, const ReportOptions& options, ReportInfo* info_out) {
  const fs::path d = dir, sj = d / "summary.json";
  if (!fs::is_directory(d)) throw InputError(dir, "not a results directory");
  if (!fs::exists(sj)) throw InputError(sj.string(), "missing: run 'foresight run' (or 'foresight summary') first");
  const json s = read_json_file(sj.string());
  if (!s.is_object() || !s.contains("groups") || !s["groups"].is_array())
    throw InputError(sj.string() + ": /groups", "expected a summary with a list of groups");
  ReportInfo info;
  const bool tracking = s.value("kind", "") == "tracking";
  std::string body;
  body += "<h1>" + xml_escape(s.value("experiment", "experiment")) + "</h1>\n<p class=\"meta\">seed " +
          xml_escape(s.contains("seed") ? s["seed"].dump() : "?") + " · " +
          xml_escape(s.contains("trials") ? s["trials"].dump() : "?") + " trials per configuration · version " +
          xml_escape(s.value("version", "?")) + "</p>\n";
  body += "<nav><a href=\"#tables\">Tables</a> · <a href=\"#charts\">Charts</a>";
  if (!tracking) body += " · <a href=\"#viewer\">Episodes</a>";
  body += "</nav>\n";
  json episodes = json::array();
  if (!tracking) {
    episodes = inline_episodes(d / "results.db", s, options, info);
    body += "<section id=\"viewer\"><h2>Episodes</h2>\n";
    if (episodes.empty()) {
      body += "<p>No recorded episodes: run with <code>--record N</code>, or record one trial with "
              "<code>foresight replay " + xml_escape(dir) + " --trial T --config C</code>.</p>\n";
    } else {
      body += "<p>Every method of one recorded trial, side by side, at the same tick. Grey: static obstacles; "
              "shaded orange: cells the forecast blocks for the planner (darker: sooner); red dots: the "
              "obstacles' true positions; blue: the estimated means with their 95 % covariance ellipses; "
              "+: measurements; green square: the robot, its plan in the method's colour and its track so far; "
              "a red cross marks a failure where and when it happened.</p>\n"
              "<div class=\"controls\"><label>trial <select id=\"ep\"></select></label> "
              "<button id=\"play\">play</button> <button id=\"back\">◀ step</button> "
              "<button id=\"fwd\">step ▶</button> <input id=\"slider\" type=\"range\" min=\"0\" value=\"0\"> "
              "<span id=\"tick\"></span></div>\n<div id=\"panels\"></div>\n";
      if (info.episodes_left_out)
        body += "<p>" + std::to_string(info.episodes_left_out) +
                " recorded episode(s) left out to keep this page small.</p>\n";
    }
    body += "</section>\n";
  }
  body += "<section id=\"tables\">" + comparisons_html(s);
  const fs::path md = d / "summary.md";
  if (fs::exists(md)) {  // without its title and version line, which the page's header repeats
    std::string text = slurp(md);
    const size_t at = text.find("\n## ");
    if (text.rfind("# ", 0) == 0 && at != std::string::npos) text = text.substr(at + 1);
    body += markdown_html(text);
  }
  body += "</section>\n<section id=\"charts\">" + figures_html(dir) + "</section>\n";
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" +
                     xml_escape(s.value("experiment", "report")) + " — foresight report</title><style>" + kStyle +
                     "</style><script>window.onerror=function(m,u,l){var s=document.getElementById('status');"
                     "if(s){s.setAttribute('data-state','js-error');s.textContent='js-error: '+m+' line '+l;}};"
                     "</script></head>\n<body>\n<div id=\"status\" data-state=\"loading\"></div>\n" +
                     body + "<script type=\"application/json\" id=\"episodes\">" + script_json(episodes) +
                     "</script>\n<script>" + kViewerScript + "</script>\n</body></html>\n";
  info.bytes = html.size();
  if (info_out) *info_out = info;
  return html;
}


}  // namespace

}  // namespace foresight::experiments
