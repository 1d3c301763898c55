using System.Globalization;
using ScottPlot;

namespace Clumsy.Sim.Missions;

/// <summary>The PNG plots of a mission run (ScottPlot): the path driven against the path planned, and the tick lateness histogram.</summary>
internal static class MissionPlots
{
    /// <summary>Lateness at or below this, µs, is drawn in the first bin (a log axis has no 0).</summary>
    private const double FloorUs = 0.1;

    /// <summary>Histogram bins per decade of lateness.</summary>
    private const int BinsPerDecade = 10;

    /// <summary>
    /// trajectory.png: the planned segments (dashed), the driven path (true pose, every tick), the
    /// obstacles as circles with their times, and a marker where each stop happened.
    /// </summary>
    /// <param name="path">The file.</param>
    /// <param name="mission">The mission.</param>
    /// <param name="samples">The tick samples.</param>
    /// <param name="stops">Where the vehicle was stopped.</param>
    /// <param name="end">The true pose at the end.</param>
    /// <param name="crossTrack">Each sample's cross-track error, mm (the largest is marked).</param>
    public static void Trajectory(string path, Mission mission, IReadOnlyList<TickSample> samples, IReadOnlyList<StopMarker> stops, ClumsyCore.Pose end, IReadOnlyList<double> crossTrack)
    {
        var plt = new Plot();
        if (crossTrack.Count > 0)
        {
            int worst = 0;
            for (int i = 1; i < crossTrack.Count; i++)
            {
                worst = Math.Abs(crossTrack[i]) > Math.Abs(crossTrack[worst]) ? i : worst;
            }

            SimulatedVehicleState w = samples[worst].State;
            var mark = plt.Add.Marker(w.X / 1000, w.Y / 1000, MarkerShape.OpenDiamond, 14, Colors.Purple);
            mark.LegendText = string.Create(CultureInfo.InvariantCulture, $"largest distance from the plan: {Math.Abs(crossTrack[worst]):0.0} mm");
        }

        bool first = true;
        foreach ((_, ActionSpec action) in mission.AllActions)
        {
            if (action is LineAction l)
            {
                var seg = plt.Add.Line(l.SrcX / 1000, l.SrcY / 1000, l.DstX / 1000, l.DstY / 1000);
                seg.LineColor = Colors.Gray;
                seg.LineWidth = 2;
                seg.LinePattern = LinePattern.Dashed;
                seg.LegendText = first ? "planned" : string.Empty;
                first = false;
            }
            else if (action is PathAction p)
            {
                var xs = new List<double>();
                var ys = new List<double>();
                foreach (ClumsyCore.PathSegment s in p.Path.Segments)
                {
                    int n = Math.Max(2, (int)Math.Ceiling(s.Length / 50));
                    for (int i = 0; i <= n; i++)
                    {
                        (double x, double y) = s.PointAt(s.Length * i / n);
                        xs.Add(x / 1000);
                        ys.Add(y / 1000);
                    }
                }

                var curve = plt.Add.ScatterLine(xs.ToArray(), ys.ToArray());
                curve.LineColor = Colors.Gray;
                curve.LineWidth = 2;
                curve.LinePattern = LinePattern.Dashed;
                curve.MarkerSize = 0;
                curve.LegendText = first ? "planned" : string.Empty;
                first = false;
            }
        }

        foreach (ObstacleSpec o in mission.Obstacles)
        {
            var c = plt.Add.Circle(o.Obstacle.X / 1000, o.Obstacle.Y / 1000, o.Obstacle.Radius / 1000);
            c.FillColor = Colors.Orange.WithAlpha(0.35);
            c.LineColor = Colors.DarkOrange;
            c.LineWidth = 2;
            string when = o.AppearAtMs > 0 || o.DisappearAtMs is not null
                ? string.Create(CultureInfo.InvariantCulture, $"\n{o.AppearAtMs / 1000:0.#} s – {(o.DisappearAtMs is double d ? (d / 1000).ToString("0.#", CultureInfo.InvariantCulture) + " s" : "end")}")
                : string.Empty;
            var label = plt.Add.Text(o.Obstacle.Name + when, o.Obstacle.X / 1000, (o.Obstacle.Y + o.Obstacle.Radius) / 1000);
            label.LabelFontSize = 12;
            label.LabelFontColor = Colors.DarkOrange;
            label.LabelAlignment = Alignment.LowerCenter;
        }

        if (samples.Count > 0)
        {
            double[] xs = [.. samples.Select(s => s.State.X / 1000)];
            double[] ys = [.. samples.Select(s => s.State.Y / 1000)];
            var driven = plt.Add.ScatterLine(xs, ys);
            driven.Color = Colors.RoyalBlue;
            driven.LineWidth = 2;
            driven.LegendText = "driven (true pose of the rear axle)";

            var start = plt.Add.Marker(xs[0], ys[0], MarkerShape.OpenCircle, 18, Colors.Green);
            start.MarkerLineWidth = 3;
            start.LegendText = "start";
        }

        Footprint(plt, mission.Vehicle, end.X, end.Y, end.Heading, Colors.Black.WithAlpha(0.6), "vehicle at the end");
        var endMarker = plt.Add.Marker(end.X / 1000, end.Y / 1000, MarkerShape.FilledSquare, 8, Colors.Black);
        endMarker.LegendText = "end (rear-axle centre)";

        foreach (IGrouping<StopKind, StopMarker> kind in stops.GroupBy(s => s.Kind))
        {
            (MarkerShape shape, Color color, string legend) = kind.Key switch
            {
                StopKind.Condition => (MarkerShape.FilledTriangleUp, Colors.OrangeRed, "stop: DoUntil condition fired"),
                StopKind.Stopped => (MarkerShape.Eks, Colors.Red, "stop: watchdog / DriveStop"),
                _ => (MarkerShape.Cross, Colors.Purple, "stop: the action threw"),
            };
            bool firstOfKind = true;
            foreach (StopMarker s in kind)
            {
                Footprint(plt, mission.Vehicle, s.X, s.Y, s.Heading, color.WithAlpha(0.7), null);
                var m = plt.Add.Marker(s.X / 1000, s.Y / 1000, shape, 14, color);
                m.LegendText = firstOfKind ? legend : string.Empty;
                firstOfKind = false;
                // A condition's stop is marked when it fires; a watchdog's or an exception's when the task has ended (the vehicle at rest).
                string text = s.Kind == StopKind.Condition
                    ? string.Create(CultureInfo.InvariantCulture, $"{s.Label} stop @ {s.TimeNs / 1e9:0.0} s")
                    : string.Create(CultureInfo.InvariantCulture, $"{s.Label} stop (task ended @ {s.TimeNs / 1e9:0.0} s)");
                var t = plt.Add.Text(text, s.X / 1000, s.Y / 1000);
                t.LabelFontSize = 11;
                t.LabelFontColor = color;
                t.LabelAlignment = Alignment.UpperLeft;
                t.OffsetX = 8;
                t.OffsetY = 8;
            }
        }

        plt.Title(string.Create(CultureInfo.InvariantCulture, $"{mission.Name}: path driven vs planned ({samples.Count} ticks)"), size: 16);
        plt.XLabel("x (m)");
        plt.YLabel("y (m)");
        plt.ShowLegend(Edge.Right); // outside the data area: it never covers the path
        plt.Axes.Margins(0.08, 0.15);
        plt.Axes.SquareUnits();
        plt.SavePng(path, 1200, 800);
    }

    /// <summary>Draws the vehicle's outline (rear overhang to front overhang, its width) at a pose given in mm.</summary>
    private static void Footprint(Plot plt, SimulatedVehicleOptions o, double x, double y, double heading, Color color, string? legend)
    {
        double front = o.Wheelbase + o.FrontOverhang;
        double rear = -o.RearOverhang;
        double half = o.Width / 2;
        (double Along, double Across)[] corners = [(rear, -half), (front, -half), (front, half), (rear, half)];
        double cos = Math.Cos(heading);
        double sin = Math.Sin(heading);
        double[] xs = [.. corners.Select(c => (x + (c.Along * cos) - (c.Across * sin)) / 1000)];
        double[] ys = [.. corners.Select(c => (y + (c.Along * sin) + (c.Across * cos)) / 1000)];
        var outline = plt.Add.Polygon(xs, ys);
        outline.FillColor = Colors.Transparent;
        outline.LineColor = color;
        outline.LineWidth = 1.5f;
        if (legend is not null)
        {
            outline.LegendText = legend;
        }
    }

    /// <summary>timing.png: the histogram of tick lateness over every DriveTask of the mission (log-scaled axes), p50/p99/max marked.</summary>
    /// <param name="path">The file.</param>
    /// <param name="mission">The mission.</param>
    /// <param name="ticks">The merged tick statistics.</param>
    /// <param name="virtualTime">Whether the run was in virtual time (every tick on its deadline).</param>
    public static void Timing(string path, Mission mission, TickSummary ticks, bool virtualTime)
    {
        var plt = new Plot();
        long total = ticks.Histogram.Sum(b => b.Count);
        double maxUs = Math.Max(FloorUs, ticks.LatenessMaxNs / 1e3);
        double lo = Math.Log10(FloorUs);
        double hi = Math.Max(lo + 2, Math.Ceiling(Math.Log10(maxUs) + 1e-9));
        int bins = (int)Math.Round((hi - lo) * BinsPerDecade);
        long[] counts = new long[bins];
        foreach ((long lower, long upper, long count) in ticks.Histogram)
        {
            double us = (lower + ((upper - lower) / 2.0)) / 1e3;
            int i = Math.Clamp((int)((Math.Log10(Math.Max(FloorUs, us)) - lo) * BinsPerDecade), 0, bins - 1);
            counts[i] += count;
        }

        const double yBase = -0.3;
        double width = 1.0 / BinsPerDecade;
        var bars = new List<Bar>();
        for (int i = 0; i < bins; i++)
        {
            if (counts[i] > 0)
            {
                bars.Add(new Bar
                {
                    Position = lo + ((i + 0.5) * width),
                    Value = Math.Log10(counts[i]),
                    ValueBase = yBase,
                    Size = width * 0.9,
                    FillColor = Colors.SteelBlue,
                    LineWidth = 0,
                });
            }
        }

        plt.Add.Bars(bars);
        (string Name, long Ns, Color Color)[] marks =
        [
            ("p50", ticks.LatenessP50Ns, Colors.Green),
            ("p99", ticks.LatenessP99Ns, Colors.DarkOrange),
            ("max", ticks.LatenessMaxNs, Colors.Red),
        ];
        foreach ((string name, long ns, Color color) in marks)
        {
            var line = plt.Add.VerticalLine(Math.Log10(Math.Max(FloorUs, ns / 1e3)));
            line.Color = color;
            line.LineWidth = 2;
            line.LinePattern = LinePattern.Dashed;
            line.LegendText = $"{name} = {MissionSummary.Us(ns)}";
        }

        string note = virtualTime
            ? "virtual time: every tick starts exactly on its deadline (lateness 0)"
            : "real time, DriveClock.RealTime";
        plt.Title(
            string.Create(CultureInfo.InvariantCulture, $"{mission.Name}: tick lateness, {total:N0} ticks of {ticks.Tasks} DriveTasks, {ticks.Overruns} overruns\n{note}"),
            size: 14);
        plt.XLabel(string.Create(CultureInfo.InvariantCulture, $"tick start minus its deadline t0 + k·P (µs, log scale; ≤ {FloorUs} µs in the first bin)"));
        plt.YLabel("ticks (log scale)");
        plt.Axes.Bottom.TickGenerator = LogTicks(FormatUs);
        plt.Axes.Left.TickGenerator = LogTicks(FormatCount);
        double yMax = bars.Count == 0 ? 1 : bars.Max(b => b.Value);
        plt.Axes.SetLimits(lo - 0.05, hi + 0.2, yBase, Math.Max(1, yMax) + 0.4); // room for the edge ticks' labels
        plt.ShowLegend(Alignment.UpperRight);
        plt.SavePng(path, 1000, 560);
    }

    private static ScottPlot.TickGenerators.NumericAutomatic LogTicks(Func<double, string> format) => new()
    {
        LabelFormatter = format,
        IntegerTicksOnly = true,
        MinorTickGenerator = new ScottPlot.TickGenerators.LogMinorTickGenerator(),
    };

    private static string FormatUs(double log10Us)
    {
        double us = Math.Pow(10, log10Us);
        return us >= 1e3
            ? (us / 1e3).ToString("0.###", CultureInfo.InvariantCulture) + " ms"
            : us.ToString("0.###", CultureInfo.InvariantCulture) + " µs";
    }

    private static string FormatCount(double log10) =>
        log10 < -0.01 ? string.Empty : Math.Pow(10, log10).ToString("N0", CultureInfo.InvariantCulture);
}
