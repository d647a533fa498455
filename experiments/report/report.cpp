#include "experiments/report/report.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/chi2.hpp"
#include "core/error.hpp"
#include "experiments/episode/episode.hpp"
#include "experiments/results/episode_store.hpp"
#include "experiments/spec/spec.hpp"

namespace fs = std::filesystem;

namespace foresight::experiments {

namespace {
const char* kStyle = R"css(
body{font-family:sans-serif;margin:1.5em auto;max-width:1400px;color:#222;padding:0 1em}
h1{margin-bottom:0}.meta{color:#666;margin-top:.2em}
table{border-collapse:collapse;margin:.5em 0 1em;font-size:13px}
td,th{border:1px solid #ccc;padding:3px 7px;text-align:right}th{background:#f2f2f2}
td:first-child,th:first-child{text-align:left}
.charts{display:flex;flex-wrap:wrap;gap:8px}figure{margin:0;border:1px solid #eee}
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

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

double num(const json& g, const std::string& key) {
  if (!g.is_object() || !g.contains(key)) return std::nan("");
  const json& v = g[key];
  return v.is_number() ? v.get<double>() : std::nan("");
}

// The 95 % interval of metric `key` of a group: "<key>_ci95" when present,
// else the older keys (failure_rate_ci95, path_length_ci95_half).
std::pair<double, double> interval(const json& g, const std::string& key) {
  const std::string ci = key + "_ci95";
  if (g.contains(ci) && g[ci].is_array() && g[ci].size() == 2 && g[ci][0].is_number() && g[ci][1].is_number())
    return {g[ci][0].get<double>(), g[ci][1].get<double>()};
  if (key == "path_length_mean") {
    const double m = num(g, key), h = num(g, "path_length_ci95_half");
    if (std::isfinite(h)) return {m - h, m + h};
  }
  return {std::nan(""), std::nan("")};
}

std::string fmt(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  char b[64];
  if (std::fabs(v) >= 1e6) std::snprintf(b, sizeof b, "%.2e", v);
  else std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

// Markdown of summary.md (headings, pipe tables, paragraphs) as HTML.
std::string markdown_html(const std::string& md) {
  std::string html, para;
  std::istringstream in(md);
  std::string line;
  bool in_table = false, header = false;
  auto flush_para = [&]() {
    if (!para.empty()) html += "<p>" + xml_escape(para) + "</p>\n";
    para.clear();
  };
  auto cells = [](const std::string& l) {
    std::vector<std::string> out;
    std::string cur;
    for (size_t i = 1; i < l.size(); ++i) {
      if (l[i] == '|') {
        out.push_back(cur);
        cur.clear();
      } else {
        cur += l[i];
      }
    }
    for (auto& c : out) {
      while (!c.empty() && c.front() == ' ') c.erase(c.begin());
      while (!c.empty() && c.back() == ' ') c.pop_back();
    }
    return out;
  };
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '|') {
      flush_para();
      if (!in_table) {
        html += "<table>";
        in_table = true;
        header = true;
      }
      if (line.find("---") != std::string::npos && line.find_first_not_of("|-: ") == std::string::npos) continue;
      html += "<tr>";
      for (const auto& c : cells(line)) html += (header ? "<th>" : "<td>") + xml_escape(c) + (header ? "</th>" : "</td>");
      html += "</tr>\n";
      header = false;
      continue;
    }
    if (in_table) {
      html += "</table>\n";
      in_table = false;
    }
    if (line.empty()) {
      flush_para();
    } else if (line[0] == '#') {
      flush_para();
      const size_t level = std::min<size_t>(line.find_first_not_of('#'), 4);
      const std::string h = "h" + std::to_string(level + 1);
      html += "<" + h + ">" + xml_escape(line.substr(line.find_first_not_of("# "))) + "</" + h + ">\n";
    } else {
      para += (para.empty() ? "" : " ") + line;
    }
  }
  if (in_table) html += "</table>\n";
  flush_para();
  return html;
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
                  "<th>planning time median a−b, ms</th><th>r</th><th>p (Holm)</th><th>path length median a−b</th>"
                  "<th>r</th><th>p (Holm)</th></tr>\n";
  for (const auto& c : s["comparisons"]) {
    const int ci = c.value("config", 0);
    const json f = c.value("failure", json::object()), t = c.value("planning_time_ms", json::object()),
               l = c.value("path_length", json::object());
    auto p = [&](const json& g) { return fmt(num(g, "p_holm"), 3) + " " + stars(num(g, "p_holm")); };
    h += "<tr><td>" + xml_escape(labels.count(ci) ? labels[ci] : std::to_string(ci)) + "</td><td>" +
         xml_escape(c.value("a", "")) + "</td><td>" + xml_escape(c.value("b", "")) + "</td><td>" +
         fmt(num(f, "a_only"), 0) + " / " + fmt(num(f, "b_only"), 0) + "</td><td>" + fmt(num(f, "odds_ratio"), 2) +
         "</td><td>" + p(f) + "</td><td>" + fmt(num(t, "median_diff"), 3) + "</td><td>" +
         fmt(num(t, "rank_biserial"), 2) + "</td><td>" + p(t) + "</td><td>" + fmt(num(l, "median_diff"), 2) +
         "</td><td>" + fmt(num(l, "rank_biserial"), 2) + "</td><td>" + p(l) + "</td></tr>\n";
  }
  return h + "</table>\n";
}

const json* find_group(const json& s, const std::string& config, const std::string& method) {
  for (const auto& g : s["groups"])
    if (g["config"].value("label", "") == config && g.value("method", "") == method) return &g;
  return nullptr;
}

struct Metric {
  const char* key;
  const char* title;
  double scale;
};
const Metric kMetrics[] = {{"failure_rate", "Failure rate, %", 100},
                           {"planning_time_ms_mean", "Planning time per call, ms", 1},
                           {"path_length_mean", "Path length (successful trials), cells", 1}};

Series metric_series(const json& s, const std::string& method, const std::vector<std::string>& configs,
                     const Metric& m) {
  Series ser{method, {}, {}, {}};
  for (const auto& c : configs) {
    const json* g = find_group(s, c, method);
    const double v = g ? num(*g, m.key) : std::nan("");
    const auto ci = g ? interval(*g, m.key) : std::pair{std::nan(""), std::nan("")};
    ser.y.push_back(v * m.scale);
    ser.lo.push_back(ci.first * m.scale);
    ser.hi.push_back(ci.second * m.scale);
  }
  return ser;
}

// Charts of a planning experiment's summary.json.
std::string planning_charts(const json& s) {
  std::vector<std::string> methods;
  for (const auto& m : s.value("methods", json::array())) methods.push_back(m.get<std::string>());
  std::vector<std::string> configs;
  std::vector<json> overrides;
  for (const auto& c : s.value("configs", json::array())) {
    configs.push_back(c.value("label", ""));
    overrides.push_back(c.value("overrides", json::object()));
  }
  if (methods.empty() || configs.empty()) return "";
  std::string h = "<h2>Per configuration</h2>\n<p>Bars: the group's value; whiskers: its 95 % interval "
                  "(failure rate: Wilson; means: bootstrap when summary.json has it, else the normal "
                  "approximation).</p>\n<div class=\"charts\">";
  for (const auto& m : kMetrics) {
    std::vector<Series> series;
    for (const auto& meth : methods) series.push_back(metric_series(s, meth, configs, m));
    h += "<figure>" + bar_chart(m.title, m.title, configs, series) + "</figure>";
  }
  h += "</div>\n";
  // Metrics against each swept parameter, the other parameters held at each of their combinations.
  std::set<std::string> params;
  for (const auto& o : overrides)
    for (auto it = o.begin(); it != o.end(); ++it)
      if (it.value().is_number()) params.insert(it.key());
  for (const auto& p : params) {
    std::map<std::string, std::vector<size_t>> by_rest;  // the other overrides -> configs
    for (size_t c = 0; c < overrides.size(); ++c) {
      if (!overrides[c].contains(p) || !overrides[c][p].is_number()) continue;
      json rest = overrides[c];
      rest.erase(p);
      by_rest[rest.dump()].push_back(c);
    }
    h += "<h2>Against " + xml_escape(p) + "</h2>\n<div class=\"charts\">";
    int shown = 0;
    for (const auto& [rest, cs] : by_rest) {
      if (cs.size() < 2) continue;
      if (++shown > 4) {
        h += "<p>(" + std::to_string(by_rest.size() - 4) + " more combinations of the other parameters not shown)</p>";
        break;
      }
      std::vector<size_t> order = cs;
      std::sort(order.begin(), order.end(),
                [&](size_t a, size_t b) { return overrides[a][p].get<double>() < overrides[b][p].get<double>(); });
      std::vector<double> x;
      std::vector<std::string> labels;
      for (size_t c : order) {
        x.push_back(overrides[c][p].get<double>());
        labels.push_back(configs[c]);
      }
      for (const auto& m : kMetrics) {
        std::vector<Series> series;
        for (const auto& meth : methods) series.push_back(metric_series(s, meth, labels, m));
        const std::string sub = rest == "{}" ? "" : " · " + rest;
        h += "<figure>" + line_chart(m.title + sub, p, m.title, x, series) + "</figure>";
      }
    }
    h += "</div>\n";
  }
  return h;
}

// Charts of a tracking study's summary.json.
std::string tracking_charts(const json& s) {
  std::vector<std::string> scenarios, filters;
  for (const auto& g : s["groups"]) {
    const std::string sc = g["config"].value("label", ""), f = g.value("method", "");
    if (std::find(scenarios.begin(), scenarios.end(), sc) == scenarios.end()) scenarios.push_back(sc);
    if (std::find(filters.begin(), filters.end(), f) == filters.end()) filters.push_back(f);
  }
  std::string h = "<h2>Tracking: error against prediction horizon</h2>\n<p>Position RMSE of the current "
                  "estimate (k = 0) and of k-step predictions (cells); whiskers at k = 0 and 10: 95 % intervals "
                  "over runs.</p>\n<div class=\"charts\">";
  const std::vector<double> ks = {0, 1, 5, 10};
  for (const auto& sc : scenarios) {
    std::vector<Series> series;
    for (const auto& f : filters) {
      const json* g = find_group(s, sc, f);
      Series ser{f, {}, {}, {}};
      if (g && num(*g, "trials") > 0) {
        const double r0 = num(*g, "rmse_mean"), r10 = num(*g, "pred_rmse_10_mean");
        const double h0 = num(*g, "rmse_ci95_half"), h10 = num(*g, "pred_rmse_10_ci95_half");
        ser.y = {r0, num(*g, "pred_rmse_1_mean"), num(*g, "pred_rmse_5_mean"), r10};
        ser.lo = {r0 - h0, std::nan(""), std::nan(""), r10 - h10};
        ser.hi = {r0 + h0, std::nan(""), std::nan(""), r10 + h10};
      }
      series.push_back(ser);
    }
    h += "<figure>" + line_chart(sc + ": RMSE against horizon", "prediction horizon k, steps", "RMSE, cells", ks,
                                 series, LineOptions{{0, 0}, true, {}}) +
         "</figure>";
  }
  h += "</div>\n<h2>Tracking: consistency and cost</h2>\n<p>Mean NEES of (position, velocity) per run; the "
       "green band is the 95 % chi-square band of one step's NEES with 4 degrees of freedom [" +
       fmt(chi2_quantile(0.025, 4), 3) + ", " + fmt(chi2_quantile(0.975, 4), 2) +
       "]; a consistent filter's mean lies near 4. Time per predict + update: median, µs.</p>\n<div class=\"charts\">";
  std::vector<double> x;
  for (size_t i = 0; i < scenarios.size(); ++i) x.push_back(static_cast<double>(i));
  std::vector<Series> nees, us;
  for (const auto& f : filters) {
    Series n{f, {}, {}, {}}, u{f, {}, {}, {}};
    for (const auto& sc : scenarios) {
      const json* g = find_group(s, sc, f);
      n.y.push_back(g ? num(*g, "nees_mean") : std::nan(""));
      u.y.push_back(g ? num(*g, "step_us_median") : std::nan(""));
    }
    nees.push_back(n);
    us.push_back(u);
  }
  h += "<figure>" +
       line_chart("NEES by scenario", "scenario", "mean NEES", x, nees,
                  LineOptions{{chi2_quantile(0.025, 4), chi2_quantile(0.975, 4)}, true, scenarios}) +
       "</figure>";
  h += "<figure>" + bar_chart("Time per update, µs", "µs (median)", scenarios, us) + "</figure></div>\n";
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

// "</script>" may not appear inside an inline script.
std::string script_safe(std::string s) {
  size_t at = 0;
  while ((at = s.find("</", at)) != std::string::npos) {
    s.replace(at, 2, "<\\/");
    at += 3;
  }
  return s;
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

std::string make_report(const std::string& dir, const ReportOptions& options, ReportInfo* info_out) {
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
  body += "</section>\n<section id=\"charts\">" + (tracking ? tracking_charts(s) : planning_charts(s)) + "</section>\n";
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" +
                     xml_escape(s.value("experiment", "report")) + " — foresight report</title><style>" + kStyle +
                     "</style><script>window.onerror=function(m,u,l){var s=document.getElementById('status');"
                     "if(s){s.setAttribute('data-state','js-error');s.textContent='js-error: '+m+' line '+l;}};"
                     "</script></head>\n<body>\n<div id=\"status\" data-state=\"loading\"></div>\n" +
                     body + "<script type=\"application/json\" id=\"episodes\">" + script_safe(episodes.dump()) +
                     "</script>\n<script>" + kViewerScript + "</script>\n</body></html>\n";
  info.bytes = html.size();
  if (info_out) *info_out = info;
  return html;
}


}  // namespace foresight::experiments
