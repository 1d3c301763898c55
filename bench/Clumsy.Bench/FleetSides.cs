using System.Collections.Concurrent;
using System.Diagnostics;
using System.Diagnostics.Metrics;
using System.Globalization;
using System.Text.Json;
using Clumsy.Sim;
using Clumsy.Vda5050;
using ClumsyCore;

namespace Clumsy.Bench;

/// <summary>Where the fleet's vehicles run for <see cref="FleetBench"/>: in this process, or in child processes.</summary>
internal abstract class FleetSide : IAsyncDisposable
{
    /// <summary>Starts the measured window: tick lateness and CPU from now.</summary>
    public abstract Task BeginWindowAsync();

    /// <summary>Ends the window: the vehicles' processes' CPU, % of one core summed, and each vehicle's tick-lateness p99, ns.</summary>
    public abstract Task<(double CpuPercent, long[] LatenessP99)> EndWindowAsync();

    public abstract ValueTask DisposeAsync();
}

/// <summary>
/// Vehicles <c>sim{first+1}</c>… in this process, as the fleet command makes them: a
/// <see cref="SimulatedVehicle"/> in its lane (3 m apart), a <see cref="Vda5050Vehicle"/> on one shared
/// <see cref="DriveTaskScheduler"/> (1 worker, 400 µs tolerance) and its own <see cref="Vda5050MqttClient"/>
/// to the broker, visualization every 1 s.
/// </summary>
internal sealed class InProcessFleet : FleetSide
{
    private readonly DriveTaskScheduler _scheduler = DriveTaskScheduler.Create(DriveClock.RealTime, workers: 1, name: "fleet", tolerance: TimeSpan.FromMicroseconds(400));
    private readonly List<(SimulatedVehicle Sim, Vda5050Vehicle Vehicle, Vda5050MqttClient Mqtt)> _members = [];
    private readonly LatenessListener _lateness = new();
    private readonly Process _self = Process.GetCurrentProcess();
    private TimeSpan _cpu0;
    private long _wall0;

    private InProcessFleet()
    {
    }

    public static async Task<InProcessFleet> StartAsync(int port, int first, int count)
    {
        var fleet = new InProcessFleet();
        try
        {
            for (int i = first; i < first + count; i++)
            {
                string serial = string.Create(CultureInfo.InvariantCulture, $"sim{i + 1}");
                var sim = new SimulatedVehicle(serial, DriveClock.RealTime, new SimulatedVehicleOptions { StartY = 3000.0 * i, Seed = i });
                var vehicle = new Vda5050Vehicle(sim, new Vda5050VehicleOptions { SerialNumber = serial, Scheduler = fleet._scheduler, Speed = 600 });
                var mqtt = new Vda5050MqttClient(vehicle, new Vda5050MqttOptions { Port = port, VisualizationInterval = TimeSpan.FromSeconds(1) });
                fleet._members.Add((sim, vehicle, mqtt));
                await mqtt.StartAsync();
            }

            return fleet;
        }
        catch
        {
            await fleet.DisposeAsync();
            throw;
        }
    }

    public override Task BeginWindowAsync()
    {
        _lateness.Clear();
        _self.Refresh();
        _cpu0 = _self.TotalProcessorTime;
        _wall0 = Stopwatch.GetTimestamp();
        return Task.CompletedTask;
    }

    public override Task<(double CpuPercent, long[] LatenessP99)> EndWindowAsync()
    {
        _self.Refresh();
        double wall = Stopwatch.GetElapsedTime(_wall0).TotalSeconds;
        double cpu = (_self.TotalProcessorTime - _cpu0).TotalSeconds / wall * 100;
        long[] p99 = [.. _members.Select(m => _lateness.P99(m.Sim.Name))];
        return Task.FromResult((cpu, p99));
    }

    public override async ValueTask DisposeAsync()
    {
        foreach ((SimulatedVehicle sim, Vda5050Vehicle vehicle, Vda5050MqttClient mqtt) in _members)
        {
            await mqtt.DisposeAsync();
            vehicle.Dispose();
            sim.Dispose();
        }

        _members.Clear();
        _scheduler.Dispose();
        _lateness.Dispose();
        _self.Dispose();
    }

    /// <summary>
    /// A child process of the split run: <c>--fleet-child PORT FIRST COUNT</c>. Starts its vehicles,
    /// prints <c>ready</c>, then answers the parent's lines on standard input: <c>begin</c> (the window
    /// starts), <c>end</c> (prints <c>result {json}</c>), <c>stop</c> (disposes everything, exits 0).
    /// </summary>
    public static int RunChild(string[] args)
    {
        if (args.Length != 4 || !int.TryParse(args[1], CultureInfo.InvariantCulture, out int port) || !int.TryParse(args[2], CultureInfo.InvariantCulture, out int first) || !int.TryParse(args[3], CultureInfo.InvariantCulture, out int count) || count < 1)
        {
            Console.Error.WriteLine($"usage: {FleetBench.ChildFlag} PORT FIRST COUNT");
            return 2;
        }

        InProcessFleet fleet = StartAsync(port, first, count).GetAwaiter().GetResult();
        try
        {
            Console.WriteLine("ready");
            while (Console.ReadLine() is { } line)
            {
                switch (line)
                {
                    case "begin":
                        fleet.BeginWindowAsync().GetAwaiter().GetResult();
                        Console.WriteLine("begun");
                        break;
                    case "end":
                        (double cpu, long[] p99) = fleet.EndWindowAsync().GetAwaiter().GetResult();
                        Console.WriteLine("result " + JsonSerializer.Serialize(new ChildResult(cpu, p99)));
                        break;
                    case "stop":
                        return 0;
                }
            }

            return 0; // the parent went away
        }
        finally
        {
            fleet.DisposeAsync().AsTask().GetAwaiter().GetResult();
        }
    }
}

/// <summary>What a child process reports for its window.</summary>
/// <param name="CpuPercent">Its CPU, % of one core.</param>
/// <param name="LatenessP99">Each of its vehicles' tick-lateness p99, ns.</param>
internal sealed record ChildResult(double CpuPercent, long[] LatenessP99);

/// <summary>The same fleet over several processes of this benchmark (<see cref="InProcessFleet.RunChild"/>), each with its share of the vehicles: the scale-out path.</summary>
internal sealed class ChildFleet : FleetSide
{
    private static readonly TimeSpan s_answerTimeout = TimeSpan.FromSeconds(60);
    private readonly List<Process> _children = [];

    private ChildFleet()
    {
    }

    public static async Task<ChildFleet> StartAsync(int port, int n, int processes)
    {
        var fleet = new ChildFleet();
        try
        {
            string self = Environment.ProcessPath ?? throw new InvalidOperationException("the path of this process is unknown");
            for (int p = 0; p < processes; p++)
            {
                int first = n * p / processes;
                int count = (n * (p + 1) / processes) - first;
                var psi = new ProcessStartInfo(self) { RedirectStandardInput = true, RedirectStandardOutput = true, UseShellExecute = false };
                if (Path.GetFileNameWithoutExtension(self) == "dotnet")
                {
                    psi.ArgumentList.Add(typeof(ChildFleet).Assembly.Location);
                }

                foreach (string a in new[] { FleetBench.ChildFlag, $"{port}", $"{first}", $"{count}" })
                {
                    psi.ArgumentList.Add(a);
                }

                fleet._children.Add(Process.Start(psi) ?? throw new InvalidOperationException($"could not start {self}"));
            }

            foreach (Process child in fleet._children)
            {
                await ExpectAsync(child, "ready");
            }

            return fleet;
        }
        catch
        {
            await fleet.DisposeAsync();
            throw;
        }
    }

    /// <summary>Reads the child's lines until one starts with <paramref name="prefix"/>; fails after <see cref="s_answerTimeout"/> or when the child ends.</summary>
    private static async Task<string> ExpectAsync(Process child, string prefix)
    {
        using var timeout = new CancellationTokenSource(s_answerTimeout);
        while (true)
        {
            string? line;
            try
            {
                line = await child.StandardOutput.ReadLineAsync(timeout.Token);
            }
            catch (OperationCanceledException)
            {
                throw new TimeoutException($"fleet child {child.Id} did not say '{prefix}' within {s_answerTimeout.TotalSeconds:0} s");
            }

            if (line is null)
            {
                throw new InvalidOperationException($"fleet child {child.Id} ended before saying '{prefix}'");
            }

            if (line.StartsWith(prefix, StringComparison.Ordinal))
            {
                return line[prefix.Length..].Trim();
            }

            Console.WriteLine($"  [child {child.Id}] {line}");
        }
    }

    public override async Task BeginWindowAsync()
    {
        foreach (Process child in _children)
        {
            await child.StandardInput.WriteLineAsync("begin");
            await child.StandardInput.FlushAsync();
        }

        foreach (Process child in _children)
        {
            await ExpectAsync(child, "begun");
        }
    }

    public override async Task<(double CpuPercent, long[] LatenessP99)> EndWindowAsync()
    {
        foreach (Process child in _children)
        {
            await child.StandardInput.WriteLineAsync("end");
            await child.StandardInput.FlushAsync();
        }

        double cpu = 0;
        var p99 = new List<long>();
        foreach (Process child in _children)
        {
            ChildResult r = JsonSerializer.Deserialize<ChildResult>(await ExpectAsync(child, "result")) ?? throw new InvalidOperationException($"fleet child {child.Id} sent an empty result");
            cpu += r.CpuPercent;
            p99.AddRange(r.LatenessP99);
        }

        return (cpu, [.. p99]);
    }

    /// <summary>Asks every child to stop (OFFLINE, clean disconnects), waits up to 30 s each, and kills one that is still there, by its process id.</summary>
    public override async ValueTask DisposeAsync()
    {
        foreach (Process child in _children.Where(c => !c.HasExited))
        {
            try
            {
                await child.StandardInput.WriteLineAsync("stop");
                await child.StandardInput.FlushAsync();
            }
            catch (IOException)
            {
                // it ended already
            }
        }

        foreach (Process child in _children)
        {
            using var timeout = new CancellationTokenSource(TimeSpan.FromSeconds(30));
            try
            {
                await child.WaitForExitAsync(timeout.Token);
            }
            catch (OperationCanceledException)
            {
                child.Kill(entireProcessTree: true);
                await child.WaitForExitAsync();
            }

            child.Dispose();
        }

        _children.Clear();
    }
}

/// <summary>Collects tick lateness per pilot from the engine's metrics (tag <c>clumsy.pilot.name</c>).</summary>
internal sealed class LatenessListener : IDisposable
{
    /// <summary>The engine's meter, as README.md's "Metrics" documents it (what any listener outside the library sees).</summary>
    private const string MeterName = "Clumsy.DriveTask";

    /// <summary>The tag that names the pilot (the vehicle) on every measurement.</summary>
    private const string PilotTag = "clumsy.pilot.name";

    private readonly MeterListener _listener = new();
    private readonly ConcurrentDictionary<string, ConcurrentBag<long>> _samples = new();

    public LatenessListener()
    {
        _listener.InstrumentPublished = (instrument, l) =>
        {
            if (instrument.Meter.Name == MeterName && instrument.Name == "clumsy.drivetask.tick.lateness")
            {
                l.EnableMeasurementEvents(instrument);
            }
        };
        _listener.SetMeasurementEventCallback<double>((_, value, tags, _) =>
        {
            foreach (KeyValuePair<string, object?> t in tags)
            {
                if (t.Key == PilotTag && t.Value is string pilot)
                {
                    _samples.GetOrAdd(pilot, _ => []).Add((long)(value * 1e9));
                }
            }
        });
        _listener.Start();
    }

    public void Clear() => _samples.Clear();

    public long P99(string pilot) => _samples.TryGetValue(pilot, out var bag) && !bag.IsEmpty ? new Distribution(bag).Percentile(0.99) : 0;

    public void Dispose() => _listener.Dispose();
}
