using System.Diagnostics.Metrics;
using ClumsyCore.Tests.Pilot;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// The <c>Clumsy.DriveTask</c> meter: OpenTelemetry names and units, and every measurement tagged with
/// the pilot and the task name. Tests of other classes run beside these, so each test keeps only the
/// measurements tagged with its own unique names.
/// </summary>
public sealed class MetricsTests
{
    private const string Meter = "Clumsy.DriveTask";

    private sealed record Measurement(string Instrument, string? Unit, double Value, Dictionary<string, object?> Tags);

    /// <summary>Listens to the meter; keeps the measurements whose tag <c>tag</c> is <c>value</c> (the constructor's arguments).</summary>
    private sealed class Recorder : IDisposable
    {
        private readonly MeterListener _listener = new();
        private readonly List<Measurement> _seen = [];

        public Recorder(string tag, string value)
        {
            _listener.InstrumentPublished = (instrument, listener) =>
            {
                if (instrument.Meter.Name == Meter)
                {
                    listener.EnableMeasurementEvents(instrument);
                }
            };
            void Keep(Instrument instrument, double v, ReadOnlySpan<KeyValuePair<string, object?>> tags)
            {
                var d = new Dictionary<string, object?>();
                foreach (KeyValuePair<string, object?> t in tags)
                {
                    d[t.Key] = t.Value;
                }

                if (d.TryGetValue(tag, out object? mine) && Equals(mine, value))
                {
                    lock (_seen)
                    {
                        _seen.Add(new Measurement(instrument.Name, instrument.Unit, v, d));
                    }
                }
            }

            _listener.SetMeasurementEventCallback<long>((i, v, tags, _) => Keep(i, v, tags));
            _listener.SetMeasurementEventCallback<double>((i, v, tags, _) => Keep(i, v, tags));
            _listener.Start();
        }

        public List<Measurement> Seen
        {
            get
            {
                lock (_seen)
                {
                    return [.. _seen];
                }
            }
        }

        public void Dispose() => _listener.Dispose();
    }

    private static IEnumerable<bool> Drive(PilotBase pilot, int ticks, DriveClock clock, int slowTick = -1)
    {
        for (int i = 0; i < ticks; i++)
        {
            pilot.DObject.Set(300, 0);
            if (i == slowTick)
            {
                clock.Sleep(TimeSpan.FromMilliseconds(50)); // overruns its 20 ms slot
            }

            yield return true;
        }

        pilot.DObject.Set(0, 0);
    }

    [Fact]
    public void EveryInstrument_HasItsOpenTelemetryNameAndUnit_AndEachMeasurementCarriesThePilotAndTheTask()
    {
        string pilotName = "metrics-" + Guid.NewGuid().ToString("N");
        using var recorder = new Recorder("clumsy.pilot.name", pilotName);
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, name: pilotName);
        var options = new DriveTaskOptions { Interval = TimeSpan.FromMilliseconds(20), Name = "to dock" };

        DriveTask task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, 10, vt.Clock, slowTick: 4)), options);
        Assert.Equal(0, task.Wait());
        DriveTask stopped = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, int.MaxValue, vt.Clock)), options);
        vt.Clock.Sleep(TimeSpan.FromMilliseconds(100));
        pilot.DriveStop();
        Assert.Throws<DriveStoppedException>(() => stopped.Wait());

        List<Measurement> seen = recorder.Seen;
        var units = seen.GroupBy(m => m.Instrument).ToDictionary(g => g.Key, g => g.First().Unit);
        Assert.Equal(
            new Dictionary<string, string?>
            {
                ["clumsy.drivetask.active"] = "{task}",
                ["clumsy.drivetask.ticks"] = "{tick}",
                ["clumsy.drivetask.overruns"] = "{tick}",
                ["clumsy.drivetask.tick.lateness"] = "s",
                ["clumsy.drivetask.tick.duration"] = "s",
                ["clumsy.drivetask.stops"] = "{stop}",
            },
            units);

        Assert.All(seen, m =>
        {
            Assert.Equal(pilotName, m.Tags["clumsy.pilot.name"]);
            Assert.Equal("to dock", m.Tags["clumsy.drivetask.name"]);
        });

        double Sum(string instrument) => seen.Where(m => m.Instrument == instrument).Sum(m => m.Value);
        Assert.Equal(task.Statistics.Ticks + stopped.Statistics.Ticks, Sum("clumsy.drivetask.ticks"));
        Assert.Equal(1, Sum("clumsy.drivetask.overruns"));
        Assert.Equal(0, Sum("clumsy.drivetask.active")); // +1 and -1 for each task
        Assert.Equal(0.05, seen.Where(m => m.Instrument == "clumsy.drivetask.tick.duration").Max(m => m.Value), 9); // seconds, not ms or µs
        Assert.All(seen.Where(m => m.Instrument == "clumsy.drivetask.tick.lateness"), m => Assert.InRange(m.Value, 0, 1));

        var stops = seen.Where(m => m.Instrument == "clumsy.drivetask.stops").Select(m => (string?)m.Tags["clumsy.drivetask.stop_reason"]).ToList();
        Assert.Equal(["completed", "drive_stop"], stops);
    }

    [Fact]
    public void Lateness_IsRecordedForEveryTickButTheFirst_InSeconds_AsTheStartMinusTheDeadline()
    {
        // Tick 4 takes 50 ms of a 20 ms slot, so tick 5 starts late by a known amount on the virtual
        // clock; every other tick starts on its deadline. The first tick has no deadline of its own
        // (it runs at once), so it gives no lateness.
        string taskName = "lateness-" + Guid.NewGuid().ToString("N");
        using var recorder = new Recorder("clumsy.drivetask.name", taskName);
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, name: "lateness");
        var options = new DriveTaskOptions { Interval = TimeSpan.FromMilliseconds(20), Name = taskName };

        DriveTask task = DriveTask.WaitDriveTaskBegin(pilot.Bind(Drive(pilot, 10, vt.Clock, slowTick: 4)), options);
        Assert.Equal(0, task.Wait());

        double[] Lateness(Recorder r) => [.. r.Seen.Where(m => m.Instrument == "clumsy.drivetask.tick.lateness").Select(m => m.Value)];

        // 11 ticks: 10 that yielded and the one whose MoveNext() ended the movement. On the virtual
        // clock each starts on its deadline; after the overrun the task resumes at the next slot in
        // phase, on time, so the overrun shows in the overrun count and not as lateness.
        Assert.Equal(11, task.Statistics.Ticks);
        Assert.Equal(Enumerable.Repeat(0.0, 10), Lateness(recorder));

        // On the real clock a wake-up is a little late, never early: the figure is in seconds (not
        // nanoseconds), and positive (start minus deadline, not the other way round or a sum).
        string realName = "lateness-real-" + Guid.NewGuid().ToString("N");
        using var real = new Recorder("clumsy.drivetask.name", realName);
        using var realPilot = new TestPilot(DriveClock.RealTime, name: "lateness-real");
        DriveTask.WaitDriveTask(realPilot.Bind(Drive(realPilot, 5, DriveClock.RealTime)), new DriveTaskOptions { Interval = TimeSpan.FromMilliseconds(2), Name = realName });
        double[] late = Lateness(real);
        Assert.Equal(5, late.Length);
        Assert.All(late, v => Assert.InRange(v, 0, 1));
        Assert.True(late.Max() > 0, "every wake-up on the real clock exactly on its nanosecond: " + string.Join(" ", late));
    }

    [Fact]
    public void AnUnnamedTaskIsTaggedUnnamed_AndATaskWithNoPilotHasNoPilotTag()
    {
        string pilotName = "metrics-" + Guid.NewGuid().ToString("N");
        using var byPilot = new Recorder("clumsy.pilot.name", pilotName);
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, name: pilotName);
        DriveTask.WaitDriveTask(pilot.Bind(Drive(pilot, 3, vt.Clock)), new DriveTaskOptions { Interval = TimeSpan.FromMilliseconds(20) });
        Assert.NotEmpty(byPilot.Seen);
        Assert.All(byPilot.Seen, m => Assert.Equal("unnamed", m.Tags["clumsy.drivetask.name"])); // not DriveTask#N: one series, not one per run

        string taskName = "no-pilot-" + Guid.NewGuid().ToString("N");
        using var byTask = new Recorder("clumsy.drivetask.name", taskName);
        var probe = new Probe(vt.Clock);
        DriveTask.WaitDriveTask(probe.Movement(3), new DriveTaskOptions { Clock = vt.Clock, Interval = TimeSpan.FromMilliseconds(20), Name = taskName });
        Assert.NotEmpty(byTask.Seen);
        Assert.All(byTask.Seen, m => Assert.False(m.Tags.ContainsKey("clumsy.pilot.name")));
    }

    [Fact]
    public void WithAListener_ATickAllocatesNothing()
    {
        // The listener's own callbacks allocate nothing either, so what a tick allocates is the engine's.
        long measurements = 0;
        using var listener = new MeterListener
        {
            InstrumentPublished = (i, l) =>
            {
                if (i.Meter.Name == Meter)
                {
                    l.EnableMeasurementEvents(i);
                }
            },
        };
        listener.SetMeasurementEventCallback<long>((_, _, _, _) => Interlocked.Increment(ref measurements));
        listener.SetMeasurementEventCallback<double>((_, _, _, _) => Interlocked.Increment(ref measurements));
        listener.Start();

        using var pilot = new TestPilot(DriveClock.RealTime, name: "metrics-alloc");
        var allocated = new long[60];
        IEnumerable<bool> Measure()
        {
            for (int i = 0; i < allocated.Length; i++)
            {
                allocated[i] = GC.GetAllocatedBytesForCurrentThread();
                yield return true;
            }
        }

        DriveTask.WaitDriveTask(pilot.Bind(Measure()), new DriveTaskOptions { Interval = TimeSpan.FromMilliseconds(1), Name = "alloc", Spin = TimeSpan.Zero });
        Assert.True(Interlocked.Read(ref measurements) > 100);
        Assert.Equal(allocated[10], allocated[^1]); // ticks 10 to 59, each with its measurements: 0 bytes
    }

    [Fact]
    public void EveryInstrument_HasItsDescription_TheMeterItsVersion_AndTheTickHistogramsTheirSecondBuckets()
    {
        Assert.Equal("2.0", DriveTaskTelemetry.Ticks.Meter.Version);
        Assert.Equal("Movement ticks run", DriveTaskTelemetry.Ticks.Description);
        Assert.Equal("Ticks that ended after the next deadline", DriveTaskTelemetry.Overruns.Description);
        Assert.Equal("Tick start minus its deadline", DriveTaskTelemetry.Lateness.Description);
        Assert.Equal("How long a tick's MoveNext() of the movement took", DriveTaskTelemetry.Duration.Description);
        Assert.Equal("DriveTasks ended, by reason", DriveTaskTelemetry.Stops.Description);
        Assert.Equal("DriveTasks running", DriveTaskTelemetry.Active.Description);

        // 1 µs to 1 s, in seconds: the OpenTelemetry default buckets (meant for milliseconds) would put every tick in the first one.
        double[] seconds = [0, 1e-6, 5e-6, 1e-5, 2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3, 1e-2, 2.5e-2, 5e-2, 0.1, 0.25, 0.5, 1];
        Assert.Equal(seconds, DriveTaskTelemetry.Lateness.Advice?.HistogramBucketBoundaries);
        Assert.Equal(seconds, DriveTaskTelemetry.Duration.Advice?.HistogramBucketBoundaries);
    }

    [Theory]
    [InlineData(StopReason.Completed, "completed")]
    [InlineData(StopReason.ConditionFired, "condition")]
    [InlineData(StopReason.Faulted, "faulted")]
    [InlineData(StopReason.StopRequested, "stop_requested")]
    [InlineData(StopReason.DriveStop, "drive_stop")]
    [InlineData(StopReason.Watchdog, "watchdog")]
    [InlineData(StopReason.None, "none")]
    public void EachStopReason_IsCountedUnderItsTag(StopReason reason, string tag)
    {
        string taskName = "stop-reason-" + Guid.NewGuid().ToString("N");
        using var recorder = new Recorder("clumsy.drivetask.name", taskName);
        KeyValuePair<string, object?>[] tags = DriveTaskTelemetry.TagsFor(null, taskName);

        DriveTaskTelemetry.TaskStarted(tags);
        DriveTaskTelemetry.TaskEnded(reason, tags);

        List<Measurement> seen = recorder.Seen;
        Measurement stop = Assert.Single(seen, m => m.Instrument == "clumsy.drivetask.stops");
        Assert.Equal(1, stop.Value);
        Assert.Equal(tag, stop.Tags["clumsy.drivetask.stop_reason"]);
        Assert.Equal([1.0, -1.0], seen.Where(m => m.Instrument == "clumsy.drivetask.active").Select(m => m.Value));
    }

    [Fact]
    public void TheTagsOfATaskGivenNoName_NameItUnnamed_WithOrWithoutAPilot()
    {
        Assert.Equal([new KeyValuePair<string, object?>("clumsy.drivetask.name", "unnamed")], DriveTaskTelemetry.TagsFor(null, null));
        Assert.Equal(
            [new KeyValuePair<string, object?>("clumsy.pilot.name", "agv-1"), new KeyValuePair<string, object?>("clumsy.drivetask.name", "unnamed")],
            DriveTaskTelemetry.TagsFor("agv-1", null));
        Assert.Equal([new KeyValuePair<string, object?>("clumsy.drivetask.name", "to dock")], DriveTaskTelemetry.TagsFor(null, "to dock"));
    }
}
