using System.Collections.Concurrent;
using System.Diagnostics;
using System.Globalization;
using System.Text;
using System.Text.Json;
using Clumsy.Sim;
using Clumsy.Testing;
using Clumsy.Vda5050;
using Clumsy.Vda5050.Tests;
using ClumsyCore;
using MQTTnet;

namespace Clumsy.Bench;

/// <summary>The fleet section's results: the fleet in one process, and split over <see cref="FleetBench.SplitProcesses"/>.</summary>
/// <param name="OneProcess">All vehicles in the benchmark's process.</param>
/// <param name="Split">The same vehicles in child processes, or null when that run failed to start.</param>
internal sealed record FleetResults(FleetResult OneProcess, FleetResult? Split);

/// <summary>The result of one fleet run.</summary>
/// <param name="Vehicles">Vehicles in the fleet.</param>
/// <param name="Processes">How many processes the vehicles ran in (the master and the broker not counted).</param>
/// <param name="WindowSeconds">The measured window with every vehicle driving an order, s.</param>
/// <param name="CpuPercent">The vehicles' processes' CPU over the window, % of one core, summed (the broker is a process of its own, not counted; with one process the master's client is in it).</param>
/// <param name="BrokerCpuPercent">mosquitto's CPU over the window, % of one core (from /proc), or NaN.</param>
/// <param name="FleetLatenessP99">Each vehicle's tick-lateness p99 in the fleet, ns (sorted).</param>
/// <param name="BareLatenessP99">Each vehicle's tick-lateness p99 without the fleet layer (same scheduler, same movement), ns (sorted).</param>
/// <param name="OrderToState">Order published → first state with that orderId, ns, one per vehicle.</param>
/// <param name="OrderToStamp">Order sent → the header timestamp of that first state (wall clock, ms resolution), ns: delivery to the vehicle and its work.</param>
/// <param name="StampToMaster">That state's header timestamp → received by the master (wall clock, ms resolution), ns: the way back.</param>
/// <param name="StateRequestToState">stateRequest published → the next state, ns, one per vehicle.</param>
/// <param name="PauseToStandstill">startPause published → a state with driving false, ns, one per vehicle.</param>
/// <param name="PauseToTaken">startPause published → the first state that lists that action, ns, one per vehicle: the part of <paramref name="PauseToStandstill"/> that is the message's way and the vehicle's answer, not its braking.</param>
/// <param name="BrakingNs">The longest braking time, from the cruise speed to standstill, of the same vehicles stopped without the fleet layer, ns.</param>
/// <param name="Notes">What went wrong, if anything.</param>
internal sealed record FleetResult(
    int Vehicles,
    int Processes,
    double WindowSeconds,
    double CpuPercent,
    double BrokerCpuPercent,
    long[] FleetLatenessP99,
    long[] BareLatenessP99,
    Distribution OrderToState,
    Distribution OrderToStamp,
    Distribution StampToMaster,
    Distribution StateRequestToState,
    Distribution PauseToStandstill,
    Distribution PauseToTaken,
    long BrakingNs,
    IReadOnlyList<string> Notes);

/// <summary>
/// Section 6 (issue 11): 100 simulated VDA 5050 vehicles in this process, on one shared
/// <see cref="DriveTaskScheduler"/> (the fleet design), each with its own MQTT client to a real
/// mosquitto on 127.0.0.1, each driving an order with visualization at 1 s, beside the same 100
/// vehicles driving the same line without the fleet layer.
/// </summary>
internal static class FleetBench
{
    private const double Cruise = 600; // mm/s, the vehicles' default edge speed

    /// <summary>The scale-out run: the same fleet over this many processes.</summary>
    public const int SplitProcesses = 4;

    /// <summary>The first argument of a child process of the split run: <c>--fleet-child PORT FIRST COUNT</c>.</summary>
    public const string ChildFlag = "--fleet-child";

    public static FleetResults Run(BenchOptions o)
    {
        int n = o.Quick ? 20 : 100;
        TimeSpan window = o.Quick ? TimeSpan.FromSeconds(5) : TimeSpan.FromSeconds(20);
        (long[] bare, long[] brakingTimes) = BareRun(n, window);
        long braking = brakingTimes.Length == 0 ? 0 : brakingTimes[^1];
        Console.WriteLine(Fmt.Inv($"[fleet] without the fleet layer: {n} vehicles, tick-lateness p99 median {Median(bare) / 1e3:F1} µs; a stop from {Cruise:0} mm/s to below {StandstillSpeed:0} mm/s took {Median(brakingTimes) / 1e6:F0} ms (median), {braking / 1e6:F0} ms (max)"));
        FleetResult one = FleetRun(n, 1, window, bare, braking).GetAwaiter().GetResult();
        Print(one);
        FleetResult? split = null;
        try
        {
            split = FleetRun(n, SplitProcesses, window, bare, braking).GetAwaiter().GetResult();
            Print(split);
        }
        catch (Exception e) when (e is InvalidOperationException or IOException or TimeoutException or System.ComponentModel.Win32Exception)
        {
            Console.WriteLine($"[fleet] the split run failed: {e.Message}");
        }

        return new FleetResults(one, split);
    }

    private static void Print(FleetResult r) =>
        Console.WriteLine(Fmt.Inv($"[fleet] {r.Vehicles} vehicles in {r.Processes} process(es) through mosquitto: CPU {r.CpuPercent:F1} % of a core (broker {r.BrokerCpuPercent:F1} %), order→state p99 {r.OrderToState.Percentile(0.99) / 1e6:F1} ms, stateRequest→state p99 {r.StateRequestToState.Percentile(0.99) / 1e6:F1} ms, startPause→standstill max {r.PauseToStandstill.Max / 1e6:F0} ms (braking {r.BrakingNs / 1e6:F0} ms), tick-lateness p99 median {Median(r.FleetLatenessP99) / 1e3:F1} µs"));

    /// <summary>Below this speed a Vda5050Vehicle counts as standing (its default), mm/s.</summary>
    private static readonly double StandstillSpeed = new Vda5050VehicleOptions { SerialNumber = "x" }.StandstillSpeed;

    /// <summary>
    /// The same vehicles and movement on the same kind of scheduler, no VDA 5050 and no MQTT: each
    /// vehicle's tick-lateness p99 (sorted), and then, all stopped at once, how long each took from
    /// <see cref="DriveTask.Stop"/> to a true speed below <see cref="StandstillSpeed"/> (sorted, ns): the
    /// braking time that startPause cannot beat (the simulated drive's deceleration limit and its lag).
    /// </summary>
    private static (long[] LatenessP99, long[] Braking) BareRun(int n, TimeSpan window)
    {
        using DriveTaskScheduler scheduler = DriveTaskScheduler.Create(DriveClock.RealTime, workers: 1, tolerance: TimeSpan.FromMicroseconds(400));
        var vehicles = Enumerable.Range(0, n).Select(i => new SimulatedVehicle($"bare{i}", DriveClock.RealTime, new SimulatedVehicleOptions { StartY = 3000 * i, Seed = i })).ToList();
        using var lateness = new LatenessListener();
        try
        {
            var tasks = vehicles.Select(v => DriveTask.WaitDriveTaskBegin(
                new SteeringLineFollowing { Pilot = v, srcX = 0, srcY = v.Options.StartY, dstX = 60_000, dstY = v.Options.StartY, basespeed = Cruise }.Follow(),
                new DriveTaskOptions { Name = "bare", Scheduler = scheduler })).ToList();
            Thread.Sleep(TimeSpan.FromSeconds(2)); // up to speed
            lateness.Clear();
            Thread.Sleep(window);
            long[] p99 = vehicles.Select(v => lateness.P99(v.Name)).Order().ToArray();
            long stopped = Stopwatch.GetTimestamp();
            tasks.ForEach(t => t.Stop());
            var braking = new long?[n];
            while (braking.Any(b => b is null) && Stopwatch.GetElapsedTime(stopped) < TimeSpan.FromSeconds(10))
            {
                for (int i = 0; i < n; i++)
                {
                    if (braking[i] is null && Math.Abs(vehicles[i].ActualSpeed) < StandstillSpeed)
                    {
                        braking[i] = (long)Stopwatch.GetElapsedTime(stopped).TotalNanoseconds;
                    }
                }

                Thread.Sleep(1);
            }

            foreach (DriveTask t in tasks)
            {
                try
                {
                    t.Wait();
                }
                catch (DriveStoppedException)
                {
                    // Stopped, as asked: Wait() reports a stop from outside by throwing.
                }
            }

            return (p99, [.. braking.Where(b => b is not null).Select(b => b!.Value).Order()]);
        }
        finally
        {
            vehicles.ForEach(v => v.Dispose());
        }
    }

    private static async Task<FleetResult> FleetRun(int n, int processes, TimeSpan window, long[] bare, long braking)
    {
        var notes = new List<string>();
        using Mosquitto broker = await Mosquitto.StartAsync();
        await using FleetSide side = processes == 1 ? await InProcessFleet.StartAsync(broker.Port, 0, n) : await ChildFleet.StartAsync(broker.Port, n, processes);
        var states = new ConcurrentDictionary<string, ConcurrentQueue<StateSeen>>();
        var errors = new ConcurrentDictionary<string, int>();
        IMqttClient master = new MqttClientFactory().CreateMqttClient();
        master.ApplicationMessageReceivedAsync += e =>
        {
            long at = Stopwatch.GetTimestamp();
            string topic = e.ApplicationMessage.Topic;
            if (topic.EndsWith("/state", StringComparison.Ordinal))
            {
                using var doc = JsonDocument.Parse(e.ApplicationMessage.Payload);
                string serial = doc.RootElement.GetProperty("serialNumber").GetString()!;
                DateTime stamp = DateTime.Parse(doc.RootElement.GetProperty("timestamp").GetString()!, CultureInfo.InvariantCulture, DateTimeStyles.AdjustToUniversal);
                states.GetOrAdd(serial, _ => new()).Enqueue(new StateSeen(at, DateTime.UtcNow, stamp, doc.RootElement.GetProperty("orderId").GetString(), doc.RootElement.GetProperty("driving").GetBoolean(), doc.RootElement.GetProperty("paused").GetBoolean(), doc.RootElement.GetProperty("lastNodeId").GetString(), [.. doc.RootElement.GetProperty("actionStates").EnumerateArray().Select(a => a.GetProperty("actionId").GetString() ?? "")]));
                foreach (JsonElement error in doc.RootElement.GetProperty("errors").EnumerateArray())
                {
                    errors.AddOrUpdate($"order {doc.RootElement.GetProperty("orderId").GetString()}: {error.GetProperty("errorType").GetString()} ({error.GetProperty("errorLevel").GetString()}): {error.GetProperty("errorDescription").GetString()}", 1, (_, k) => k + 1);
                }
            }

            return Task.CompletedTask;
        };
        try
        {
            // The master's socket buffers as a vehicle's (Vda5050MqttClient.SocketBufferSize says why): with
            // MQTTnet's 8 KiB the master, not the vehicles, was what a burst of states waited for.
            MqttClientOptions masterOptions = new MqttClientOptionsBuilder().WithTcpServer("127.0.0.1", broker.Port).WithClientId("bench-master").Build();
            ((MqttClientTcpOptions)masterOptions.ChannelOptions).BufferSize = 1 << 20;
            await master.ConnectAsync(masterOptions);
            await master.SubscribeAsync(new MqttClientSubscribeOptionsBuilder().WithTopicFilter("uagv/v2/Clumsy/+/state").Build());
            var stamper = new HeaderStamper("Bench", "master");

            // Warm-up, not measured: one stateRequest each way compiles the master's publishing and each
            // client's receiving (JIT: the first message of a process costs 15–40 ms here). The published
            // fleet command is compiled ahead of time (Native AOT) and has no such first time.
            for (int i = 0; i < n; i++)
            {
                await master.PublishAsync(new MqttApplicationMessageBuilder().WithTopic(Topic(i, "instantActions")).WithPayload(Instant(stamper, $"w{i}", "stateRequest")).Build());
            }

            long warm = Stopwatch.GetTimestamp();
            _ = await WaitEach(n, i => First(states, Serial(i), warm, _ => true), notes, "warm-up stateRequest → state");

            // Warm-up too: a 0.3 m order compiles the taking of an order, the state that reports it and the
            // start of an edge's DriveTask; paused while it drives and resumed, it compiles the stop of a
            // running edge and the pause (without this, the first startPause of each child process of the
            // split run waited 100–250 ms for the compiler: 25 vehicles at once, measured); the measured
            // order starts where it ends.
            for (int i = 0; i < n; i++)
            {
                Order first = Line($"w{i}", StartY(i) / 1000, 0, WarmUpMetres);
                await master.PublishAsync(new MqttApplicationMessageBuilder().WithTopic(Topic(i, "order")).WithPayload(Vda5050Json.SerializeToUtf8(stamper.Stamp(first, "order"))).Build());
            }

            _ = await WaitEach(n, i => First(states, Serial(i), warm, s => s.OrderId == $"w{i}" && s.Driving), notes, "warm-up order driving");
            for (int i = 0; i < n; i++)
            {
                await master.PublishAsync(new MqttApplicationMessageBuilder().WithTopic(Topic(i, "instantActions")).WithPayload(Instant(stamper, $"wp{i}", "startPause")).Build());
            }

            _ = await WaitEach(n, i => First(states, Serial(i), warm, s => s.Paused), notes, "warm-up pause");
            for (int i = 0; i < n; i++)
            {
                await master.PublishAsync(new MqttApplicationMessageBuilder().WithTopic(Topic(i, "instantActions")).WithPayload(Instant(stamper, $"wr{i}", "stopPause")).Build());
            }

            _ = await WaitEach(n, i => First(states, Serial(i), warm, s => s.OrderId == $"w{i}" && !s.Driving && s.LastNodeId == "b"), notes, "warm-up order driven");
            await Task.Delay(500);

            // Order received → the first state with that orderId.
            var orderSent = new long[n];
            var orderSentUtc = new DateTime[n];
            for (int i = 0; i < n; i++)
            {
                Order order = Line($"o{i}", StartY(i) / 1000, WarmUpMetres, 60);
                orderSent[i] = Stopwatch.GetTimestamp();
                orderSentUtc[i] = DateTime.UtcNow;
                await master.PublishAsync(new MqttApplicationMessageBuilder().WithTopic(Topic(i, "order")).WithPayload(Vda5050Json.SerializeToUtf8(stamper.Stamp(order, "order"))).Build());
            }

            long[] orderToState = await WaitEach(n, i => First(states, Serial(i), orderSent[i], s => s.OrderId == $"o{i}"), notes, "order → state");

            // Where that time went, by the wall clock all processes share (the state's header timestamp, ms):
            // the order sent → the vehicle stamping its state (delivery to the vehicle's process and its work
            // there), and stamped → received here (the state's way back through the broker).
            var toStamp = new List<long>();
            var stampToMaster = new List<long>();
            for (int i = 0; i < n; i++)
            {
                int k = i;
                if (FirstState(states, Serial(i), orderSent[i], s => s.OrderId == $"o{k}") is { } first)
                {
                    toStamp.Add((first.StampUtc - orderSentUtc[i]).Ticks * 100);
                    stampToMaster.Add((first.ReceivedUtc - first.StampUtc).Ticks * 100);
                }
            }
            await Task.Delay(TimeSpan.FromSeconds(2)); // up to speed

            // The window: CPU of the vehicles' processes and of the broker, tick lateness per vehicle.
            double broker0 = ProcFs.CpuSeconds(broker.BrokerProcessId);
            long w0 = Stopwatch.GetTimestamp();
            await side.BeginWindowAsync();
            await Task.Delay(window);
            (double cpu, long[] fleet) = await side.EndWindowAsync();
            int driving = Enumerable.Range(0, n).Count(i => states.TryGetValue(Serial(i), out var q) && q.LastOrDefault() is { Driving: true });
            if (driving < n)
            {
                notes.Add(Fmt.Inv($"at the end of the window only {driving} of {n} vehicles were driving"));
            }

            double wall = Stopwatch.GetElapsedTime(w0).TotalSeconds;
            double brokerCpu = (ProcFs.CpuSeconds(broker.BrokerProcessId) - broker0) / wall * 100;

            // stateRequest → the next state.
            var requestSent = new long[n];
            for (int i = 0; i < n; i++)
            {
                requestSent[i] = Stopwatch.GetTimestamp();
                await master.PublishAsync(new MqttApplicationMessageBuilder().WithTopic(Topic(i, "instantActions")).WithPayload(Instant(stamper, $"sr{i}", "stateRequest")).Build());
            }

            long[] requestToState = await WaitEach(n, i => First(states, Serial(i), requestSent[i], _ => true), notes, "stateRequest → state");

            // startPause → a state with driving false.
            var pauseSent = new long[n];
            for (int i = 0; i < n; i++)
            {
                pauseSent[i] = Stopwatch.GetTimestamp();
                await master.PublishAsync(new MqttApplicationMessageBuilder().WithTopic(Topic(i, "instantActions")).WithPayload(Instant(stamper, $"p{i}", "startPause")).Build());
            }

            long[] pauseToStop = await WaitEach(n, i => First(states, Serial(i), pauseSent[i], s => !s.Driving), notes, "startPause → standstill");
            long[] pauseToTaken = await WaitEach(n, i => First(states, Serial(i), pauseSent[i], s => s.ActionIds.Contains($"p{i}")), notes, "startPause → taken");
            foreach ((string error, int count) in errors.OrderByDescending(e => e.Value).Take(5))
            {
                notes.Add(Fmt.Inv($"in {count} states: {error}"));
            }

            return new FleetResult(n, processes, wall, cpu, brokerCpu, [.. fleet.Order()], bare, new Distribution(orderToState), new Distribution([.. toStamp]), new Distribution([.. stampToMaster]), new Distribution(requestToState), new Distribution(pauseToStop), new Distribution(pauseToTaken), braking, notes);
        }
        finally
        {
            await master.DisconnectAsync();
            master.Dispose();
        }
    }

    private static string Serial(int i) => string.Create(CultureInfo.InvariantCulture, $"sim{i + 1}");

    private static string Topic(int i, string topic) => $"uagv/v2/Clumsy/{Serial(i)}/{topic}";

    /// <summary>Vehicle i's lane, mm: 3 m apart.</summary>
    private static double StartY(int i) => 3000.0 * i;

    /// <summary>Waits (at most 30 s) for each vehicle's answer; the delays in ns, a note for each missing one.</summary>
    private static async Task<long[]> WaitEach(int n, Func<int, long?> answer, List<string> notes, string what)
    {
        var result = new long?[n];
        long until = Stopwatch.GetTimestamp() + (30 * Stopwatch.Frequency);
        while (result.Any(r => r is null) && Stopwatch.GetTimestamp() < until)
        {
            for (int i = 0; i < n; i++)
            {
                result[i] ??= answer(i);
            }

            await Task.Delay(20);
        }

        int missing = result.Count(r => r is null);
        if (missing > 0)
        {
            notes.Add(Fmt.Inv($"{what}: {missing} of {n} vehicles did not answer within 30 s (left out)"));
        }

        return [.. result.Where(r => r is not null).Select(r => r!.Value)];
    }

    /// <summary>The delay from <paramref name="sent"/> to the first state of a vehicle after it that matches, ns, or null.</summary>
    private static long? First(ConcurrentDictionary<string, ConcurrentQueue<StateSeen>> states, string serial, long sent, Func<StateSeen, bool> match) =>
        FirstState(states, serial, sent, match) is { } s ? (long)((s.At - sent) * (1e9 / Stopwatch.Frequency)) : null;

    /// <summary>The first state of a vehicle received at or after <paramref name="sent"/> that matches, or null.</summary>
    private static StateSeen? FirstState(ConcurrentDictionary<string, ConcurrentQueue<StateSeen>> states, string serial, long sent, Func<StateSeen, bool> match) =>
        states.TryGetValue(serial, out var q) ? q.FirstOrDefault(s => s.At >= sent && match(s)) : null;

    /// <summary>How far the warm-up order drives each vehicle, m.</summary>
    private const double WarmUpMetres = 0.3;

    /// <summary>A line from (x0, y) to (x1, y) m, two nodes a and b, released.</summary>
    private static Order Line(string orderId, double y, double x0, double x1)
    {
        var order = new Order { OrderId = orderId, OrderUpdateId = 0 };
        order.Nodes.Add(new Node { NodeId = "a", SequenceId = 0, Released = true, NodePosition = new NodePosition { X = x0, Y = y, MapId = "map" } });
        order.Nodes.Add(new Node { NodeId = "b", SequenceId = 2, Released = true, NodePosition = new NodePosition { X = x1, Y = y, MapId = "map" } });
        order.Edges.Add(new Edge { EdgeId = "ab", SequenceId = 1, Released = true, StartNodeId = "a", EndNodeId = "b" });
        return order;
    }

    private static byte[] Instant(HeaderStamper stamper, string id, string type) =>
        Vda5050Json.SerializeToUtf8(stamper.Stamp(new InstantActions { Actions = [new VdaAction { ActionId = id, ActionType = type, BlockingType = BlockingType.Hard }] }, "instantActions"));

    private static long Median(long[] sorted) => sorted.Length == 0 ? 0 : sorted[sorted.Length / 2];

    public static void WriteTarget(StringBuilder sb, FleetResults? results)
    {
        void L(string s) => sb.Append(s).Append('\n');
        if (results is null)
        {
            L("| fleet (issue 11): 100 vehicles through mosquitto < 1 core; order → state and stateRequest → state p99 ≤ 50 ms; startPause → standstill ≤ braking + 50 ms | fleet not run | not measured |");
            return;
        }

        FleetResult r = results.OneProcess;
        L(Fmt.Inv($"| fleet (issue 11): {r.Vehicles} vehicles through mosquitto under 1 core | {r.CpuPercent:F1} % of a core (mosquitto {r.BrokerCpuPercent:F1} % more) | {(r.CpuPercent < 100 ? "PASS" : "**MISS**")} |"));
        L(Fmt.Inv($"| fleet: order → first state with it, p99 ≤ 50 ms | {r.OrderToState.Percentile(0.99) / 1e6:F1} ms ({r.OrderToState.Count} vehicles, all sent at once) | {Verdict(OrderOk(r))} |"));
        L(Fmt.Inv($"| fleet: stateRequest → state, p99 ≤ 50 ms | {r.StateRequestToState.Percentile(0.99) / 1e6:F1} ms ({r.StateRequestToState.Count} vehicles) | {Verdict(RequestOk(r))} |"));
        L(Fmt.Inv($"| fleet: startPause → driving false ≤ braking {r.BrakingNs / 1e6:F0} ms + 50 ms | max {r.PauseToStandstill.Max / 1e6:F0} ms, p99 {r.PauseToStandstill.Percentile(0.99) / 1e6:F0} ms ({r.PauseToStandstill.Count} vehicles) | {Verdict(PauseOk(r))} |"));
        L(Fmt.Inv($"| fleet: every vehicle's tick-lateness p99 as without the fleet layer | median of the vehicles' p99 {Median(r.FleetLatenessP99) / 1e3:F1} µs, worst {r.FleetLatenessP99[^1] / 1e3:F1} µs; without: median {Median(r.BareLatenessP99) / 1e3:F1} µs, worst {r.BareLatenessP99[^1] / 1e3:F1} µs | {(LatenessOk(r) ? "PASS (worst within 2× or 1 ms)" : "**MISS**")} |"));
        if (results.Split is not { } s)
        {
            L($"| fleet: the same over {SplitProcesses} processes, same per-vehicle figures | the split run failed (see the fleet section) | **MISS** |");
            return;
        }

        bool same = OrderOk(s) && RequestOk(s) && PauseOk(s) && LatenessOk(s);
        L(Fmt.Inv($"| fleet: the same {s.Vehicles} vehicles over {s.Processes} processes give the same per-vehicle figures (each target above) | order → state p99 {s.OrderToState.Percentile(0.99) / 1e6:F1} ms, stateRequest → state p99 {s.StateRequestToState.Percentile(0.99) / 1e6:F1} ms, startPause max {s.PauseToStandstill.Max / 1e6:F0} ms, lateness p99 worst {s.FleetLatenessP99[^1] / 1e3:F1} µs; CPU {s.CpuPercent:F1} % of a core in all | {Verdict(same)} |"));
    }

    private static string Verdict(bool ok) => ok ? "PASS" : "**MISS**";

    private static bool OrderOk(FleetResult r) => r.OrderToState.Count == r.Vehicles && r.OrderToState.Percentile(0.99) <= 50_000_000;

    private static bool RequestOk(FleetResult r) => r.StateRequestToState.Count == r.Vehicles && r.StateRequestToState.Percentile(0.99) <= 50_000_000;

    private static bool PauseOk(FleetResult r) => r.PauseToStandstill.Count == r.Vehicles && r.PauseToStandstill.Max <= r.BrakingNs + 50_000_000;

    private static bool LatenessOk(FleetResult r) => r.FleetLatenessP99.Length == r.Vehicles && r.FleetLatenessP99[^1] <= Math.Max(2 * r.BareLatenessP99[^1], 1_000_000);

    public static void Write(StringBuilder sb, FleetResults results)
    {
        void L(string s = "") => sb.Append(s).Append('\n');
        FleetResult one = results.OneProcess;
        L("## 6. A fleet through a real broker (issue 11)");
        L();
        L(Fmt.Inv($"{one.Vehicles} `SimulatedVehicle`s, each a `Vda5050Vehicle` with its own `Vda5050MqttClient` (its own connection and last will) to mosquitto on 127.0.0.1 (a process of its own, `set_tcp_nodelay true`, started and stopped by the benchmark), all edges' DriveTasks of a process on one `DriveTaskScheduler` (1 worker, 400 µs tolerance: the fleet design, as `clumsy fleet` has it), visualization every 1 s. An MQTT master client in the benchmark's process first sends each vehicle a stateRequest and a 0.3 m order (a warm-up, not measured: it compiles the paths a message and an edge take, which costs a JIT-compiled process 15–170 ms the first time; the published `clumsy` is compiled ahead of time and has no first time), then a 60 m order from there, all {one.Vehicles} at once; the window of {one.WindowSeconds:F1} s starts once all drive; then a stateRequest to each, then a startPause to each, all at once. Run twice: all vehicles in the benchmark's process, then split over {SplitProcesses} child processes of it (the scale-out path: vehicles anywhere that reach the broker). The same vehicles ran the same line without the VDA 5050 layer and MQTT first (the baseline), and were stopped there to measure how long braking from {Cruise:0} mm/s takes. The vehicles are not on a shared floor (each would test every other one's body every cycle: O(n²))."));
        L();
        L("| measure | one process | " + (results.Split is { } sp ? Fmt.Inv($"{sp.Processes} processes") : "split (failed)") + " |");
        L("|---|---|---|");
        void Row(string what, Func<FleetResult, string> value) => L($"| {what} | {value(one)} | {(results.Split is { } x ? value(x) : "—")} |");
        Row("vehicles' processes' CPU in the window", r => Fmt.Inv($"{r.CpuPercent:F1} % of one core"));
        Row("mosquitto's CPU in the window", r => Fmt.Inv($"{r.BrokerCpuPercent:F1} % of one core"));
        Row("order → first state with its orderId", r => Fmt.Inv($"p50 {r.OrderToState.Percentile(0.5) / 1e6:F1} ms, p99 {r.OrderToState.Percentile(0.99) / 1e6:F1} ms, max {r.OrderToState.Max / 1e6:F1} ms"));
        Row("of which: order sent → the state's header timestamp (delivery and the vehicle's work; wall clock, ms)", r => Fmt.Inv($"p50 {r.OrderToStamp.Percentile(0.5) / 1e6:F1} ms, p99 {r.OrderToStamp.Percentile(0.99) / 1e6:F1} ms, max {r.OrderToStamp.Max / 1e6:F1} ms"));
        Row("of which: header timestamp → received by the master (the way back)", r => Fmt.Inv($"p50 {r.StampToMaster.Percentile(0.5) / 1e6:F1} ms, p99 {r.StampToMaster.Percentile(0.99) / 1e6:F1} ms, max {r.StampToMaster.Max / 1e6:F1} ms"));
        Row("stateRequest → next state", r => Fmt.Inv($"p50 {r.StateRequestToState.Percentile(0.5) / 1e6:F1} ms, p99 {r.StateRequestToState.Percentile(0.99) / 1e6:F1} ms, max {r.StateRequestToState.Max / 1e6:F1} ms"));
        Row("startPause → state with driving false", r => Fmt.Inv($"p50 {r.PauseToStandstill.Percentile(0.5) / 1e6:F0} ms, p99 {r.PauseToStandstill.Percentile(0.99) / 1e6:F0} ms, max {r.PauseToStandstill.Max / 1e6:F0} ms"));
        Row("of which: startPause → the first state that lists it (the message's way and the answer; the rest is braking and the report of standstill)", r => Fmt.Inv($"p50 {r.PauseToTaken.Percentile(0.5) / 1e6:F1} ms, p99 {r.PauseToTaken.Percentile(0.99) / 1e6:F1} ms, max {r.PauseToTaken.Max / 1e6:F1} ms"));
        Row("tick-lateness p99 per vehicle, fleet", r => Fmt.Inv($"median {Median(r.FleetLatenessP99) / 1e3:F1} µs, worst {r.FleetLatenessP99[^1] / 1e3:F1} µs"));
        L(Fmt.Inv($"| tick-lateness p99 per vehicle, without the fleet layer | median {Median(one.BareLatenessP99) / 1e3:F1} µs, worst {one.BareLatenessP99[^1] / 1e3:F1} µs | (same baseline) |"));
        L(Fmt.Inv($"| braking from {Cruise:0} mm/s to below {StandstillSpeed:0} mm/s, without the fleet layer (the simulated drive's 1000 mm/s² limit and its 80 ms lag) | at most {one.BrakingNs / 1e6:F0} ms | (same baseline) |"));
        L();
        foreach (string note in one.Notes.Select(n => "one process: " + n).Concat(results.Split?.Notes.Select(n => "split: " + n) ?? []))
        {
            L($"- {note}");
        }

        L();
    }
}
