using System.CommandLine;
using System.CommandLine.Parsing;
using System.Globalization;
using Clumsy.Dashboard;
using Clumsy.Sim.Fleet;
using Clumsy.Vda5050;

namespace Clumsy.Sim.Cli;

/// <summary>
/// <c>fleet</c>: simulated VDA 5050 vehicles on an MQTT broker until Ctrl-C or SIGTERM, then OFFLINE
/// for every vehicle and exit 0. Options: <c>--broker-port N</c> (the embedded broker, default 1883),
/// <c>--broker mqtt://[user:password@]HOST:PORT</c> (an external broker; <c>mqtts://</c> for TLS),
/// <c>--vehicles N</c> (serials sim1…simN, default 3), <c>--serials a,b</c>, <c>--manufacturer</c>,
/// <c>--interface</c>, <c>--protocol-version</c>, <c>--watchdog-ms</c>, <c>--map FILE</c> (start poses
/// and map id; <see cref="FleetMap"/>), <c>--ca FILE</c> (a private CA for <c>mqtts://</c>), <c>--dashboard</c>,
/// <c>--dashboard-url URL</c>.
/// </summary>
internal static class FleetCli
{
    /// <summary>The <c>fleet</c> subcommand.</summary>
    /// <param name="output">Where to say how to connect.</param>
    /// <param name="error">Where start failures go.</param>
    /// <param name="cancellation">Ctrl-C or SIGTERM.</param>
    /// <returns>The command.</returns>
    public static Command Create(TextWriter output, TextWriter error, CancellationToken cancellation)
    {
        var brokerPort = new Option<int>("--broker-port") { Description = "Port of the embedded broker on 127.0.0.1. Default 1883.", HelpName = "N", DefaultValueFactory = _ => 1883 };
        var broker = new Option<Uri?>("--broker") { Description = "An external broker instead: mqtt://[user:password@]HOST:PORT or mqtts://… (TLS).", HelpName = "URI", CustomParser = ParseBroker };
        var vehicles = new Option<int>("--vehicles") { Description = "How many vehicles (serials sim1…simN). Default 3.", HelpName = "N", DefaultValueFactory = _ => 3 };
        var serials = new Option<string?>("--serials") { Description = "The serial numbers, comma-separated, instead of --vehicles.", HelpName = "A,B" };
        var manufacturer = new Option<string>("--manufacturer") { Description = "Manufacturer in topics and headers. Default Clumsy.", DefaultValueFactory = _ => "Clumsy" };
        var interfaceName = new Option<string>("--interface") { Description = "The first topic level. Default uagv.", DefaultValueFactory = _ => "uagv" };
        var protocol = new Option<string>("--protocol-version") { Description = "Protocol version in headers: 2.1.0 (default) or 2.0.0.", DefaultValueFactory = _ => "2.1.0" };
        protocol.AcceptOnlyFromAmong("2.1.0", "2.0.0");
        var watchdog = new Option<int?>("--watchdog-ms") { Description = "The vehicles' watchdog timeout, ms (1 – 60000). Default: DriveTaskTimeout of the configuration.", HelpName = "MS" };
        watchdog.Validators.Add(r =>
        {
            if (r.GetValueOrDefault<int?>() is int ms && ms is < 1 or > 60_000)
            {
                r.AddError("--watchdog-ms must be between 1 and 60000.");
            }
        });
        var dashboard = new Option<bool>("--dashboard") { Description = "Serve a live web view of the vehicles (map, orders, tick timing; pause, resume, cancel, emergency stop) on http://127.0.0.1:5080/." };
        var dashboardUrl = new Option<Uri?>("--dashboard-url")
        {
            Description = "Where the dashboard listens (implies --dashboard): http://HOST:PORT/. Beyond loopback every button needs the token printed at start.",
            HelpName = "URL",
            CustomParser = MissionCli.ParseDashboardUrl,
        };
        var ca = new Option<FileInfo?>("--ca") { Description = "A private CA's certificate (PEM) that the mqtts:// broker's certificate chains to; without it the system's trust applies.", HelpName = "FILE" };
        var map = new Option<FileInfo?>("--map") { Description = "Start poses and the map id: { \"mapId\": …, \"vehicles\": [ { \"serial\", \"x\", \"y\", \"theta\" } ] } in m and rad. Default: vehicle i at (0, 3·(i−1)) m heading +x; the serials are the map's unless --serials or --vehicles is given.", HelpName = "FILE" };
        var virtualTime = new Option<bool>("--virtual-time")
        {
            Description = "Run the vehicles on a virtual clock held to the wall clock's pace (see --pace): their control loops tick exactly on time whatever the host does (no lateness, no watchdog stop from a stalled host), for tests on a loaded machine; MQTT stays in real time.",
        };
        var pace = new Option<double>("--pace")
        {
            Description = "With --virtual-time: how many times as fast as the wall clock the vehicles' time goes (greater than 0, at most 1000). Default 1.",
            HelpName = "N",
            DefaultValueFactory = _ => 1,
        };
        pace.Validators.Add(r =>
        {
            if (r.GetValueOrDefault<double>() is double p && !(p > 0 && p <= 1000))
            {
                r.AddError("--pace must be greater than 0 and at most 1000.");
            }
        });
        var command = new Command("fleet", "Runs simulated VDA 5050 vehicles on an MQTT broker (the embedded one unless --broker) until Ctrl-C or SIGTERM; then publishes OFFLINE for every vehicle and exits 0.");
        foreach (Option o in new Option[] { brokerPort, broker, vehicles, serials, manufacturer, interfaceName, protocol, watchdog, map, ca, virtualTime, pace, dashboard, dashboardUrl })
        {
            command.Options.Add(o);
        }

        command.SetAction(parsed =>
        {
            FleetMap? startMap = null;
            if (parsed.GetValue(map) is FileInfo mapFile)
            {
                try
                {
                    startMap = FleetMap.Load(mapFile.FullName);
                }
                catch (FormatException e)
                {
                    error.WriteLine($"fleet: --map {e.Message}");
                    return MissionCli.UsageError;
                }
            }

            int n = parsed.GetValue(vehicles);
            string? list = parsed.GetValue(serials);
            bool countGiven = parsed.GetResult(vehicles) is { Implicit: false };
            IReadOnlyList<string> names = list is not null
                ? list.Split(',', StringSplitOptions.RemoveEmptyEntries | StringSplitOptions.TrimEntries)
                : startMap is not null && !countGiven
                    ? [.. startMap.Starts.Select(s => s.Serial)]
                    : Enumerable.Range(1, Math.Max(n, 0)).Select(i => string.Create(CultureInfo.InvariantCulture, $"sim{i}")).ToList();
            if (startMap is not null && names.FirstOrDefault(s => startMap.Starts.All(x => x.Serial != s)) is string missing)
            {
                error.WriteLine($"fleet: --map {parsed.GetValue(map)!.FullName}: the map has no start pose for vehicle '{missing}'.");
                return MissionCli.UsageError;
            }
            if (names.Count == 0)
            {
                error.WriteLine("fleet: no vehicles (--vehicles must be at least 1, or give --serials).");
                return MissionCli.UsageError;
            }

            var options = new FleetOptions
            {
                Serials = names,
                Manufacturer = parsed.GetValue(manufacturer)!,
                InterfaceName = parsed.GetValue(interfaceName)!,
                ProtocolVersion = parsed.GetValue(protocol)!,
                Broker = parsed.GetValue(broker),
                BrokerPort = parsed.GetValue(brokerPort),
                WatchdogTimeout = parsed.GetValue(watchdog) is int ms ? TimeSpan.FromMilliseconds(ms) : null,
                Map = startMap,
                CaCertificateFile = parsed.GetValue(ca)?.FullName,
                VirtualTime = parsed.GetValue(virtualTime),
                Pace = parsed.GetValue(pace),
            };
            if (parsed.GetResult(pace) is { Implicit: false } && !options.VirtualTime)
            {
                error.WriteLine("fleet: --pace is for --virtual-time: give --virtual-time as well (real time has the wall clock's pace).");
                return MissionCli.UsageError;
            }

            if (options.CaCertificateFile is not null && options.Broker?.Scheme != "mqtts")
            {
                error.WriteLine("fleet: --ca is for a TLS broker: give --broker mqtts://HOST:PORT as well.");
                return MissionCli.UsageError;
            }

            if (options.CaCertificateFile is { } caFile)
            {
                try
                {
                    _ = Vda5050MqttOptions.FromBrokerUri(options.Broker!).WithCaCertificateFile(caFile); // refused before anything starts
                }
                catch (ArgumentException e)
                {
                    error.WriteLine($"fleet: --ca: {e.Message}");
                    return MissionCli.UsageError;
                }
            }

            Uri? url = parsed.GetValue(dashboardUrl) ?? (parsed.GetValue(dashboard) ? DashboardOptions.DefaultUrl : null);
            return Run(options, url, output, error, cancellation);
        });
        return command;
    }

    private static int Run(FleetOptions options, Uri? dashboardUrl, TextWriter output, TextWriter error, CancellationToken cancellation)
    {
        // SIGINT and SIGTERM cancel it (Program registers both and keeps the runtime from ending the process):
        // the host then shuts down in order, OFFLINE for every vehicle first, and the command exits 0. A
        // registration of its own here would also swallow the second SIGTERM that is meant to kill at once.
        using var stop = CancellationTokenSource.CreateLinkedTokenSource(cancellation);
        FleetHost host;
        try
        {
            host = FleetHost.StartAsync(options, stop.Token).GetAwaiter().GetResult();
        }
        catch (Exception ex) when (stop.IsCancellationRequested)
        {
            // Ctrl-C or SIGTERM while the vehicles were still connecting: what had started has been
            // disposed (OFFLINE for each vehicle that was ONLINE); a stop asked for is not a failure,
            // even where the MQTT client reported it as a failure of its own rather than a cancellation.
            output.WriteLine("stopped while starting; every vehicle that was started is OFFLINE.");
            if (ex is not OperationCanceledException)
            {
                error.WriteLine($"fleet: while stopping: {ex.Message}");
            }

            return 0;
        }
        catch (Exception ex) when (ex is not OperationCanceledException)
        {
            error.WriteLine($"fleet: could not start: {ex.Message}");
            return 1;
        }

        DashboardServer? server = null;
        List<FleetDashboardVehicle> shown = [];
        try
        {
            if (dashboardUrl is not null)
            {
                try
                {
                    server = MissionCli.StartDashboard(dashboardUrl, output, stop.Token, host.Vehicles.Count);
                }
                catch (IOException ex)
                {
                    error.WriteLine($"fleet: --dashboard: {ex.Message.TrimEnd('.')}");
                    return 1;
                }

                foreach ((SimulatedVehicle sim, Vda5050.Vda5050Vehicle vehicle) in host.Vehicles)
                {
                    var view = new FleetDashboardVehicle(sim, vehicle);
                    shown.Add(view);
                    server.Add(view);
                }
            }

            // The broker's address only: credentials are never printed.
            string where = $"{host.Host}:{host.Port}";
            output.WriteLine($"{options.Serials.Count} vehicles on the broker at {where} ({(options.Broker is null ? "embedded" : "external")}); Ctrl-C stops them.");
            foreach (TopicPair line in host.Clients.Select(c => new TopicPair(c.Topic("order"), c.Topic("state"))))
            {
                output.WriteLine($"  orders to {line.Order}, state on {line.State}");
            }

            if (options.VirtualTime)
            {
                output.WriteLine(string.Create(CultureInfo.InvariantCulture, $"  the vehicles run on virtual time, {options.Pace:0.###}x the wall clock (--virtual-time)"));
            }

            output.WriteLine($"  e.g. mosquitto_sub -i watcher -h {host.Host} -p {host.Port} -t '{options.InterfaceName}/v2/{options.Manufacturer}/+/state'");
            output.Flush();
            stop.Token.WaitHandle.WaitOne();
        }
        finally
        {
            server?.DisposeAsync().AsTask().GetAwaiter().GetResult();
            foreach (FleetDashboardVehicle view in shown)
            {
                view.Dispose();
            }

            host.DisposeAsync().AsTask().GetAwaiter().GetResult();
            output.WriteLine("every vehicle OFFLINE; stopped.");
        }

        return 0;
    }

    private static Uri? ParseBroker(ArgumentResult result)
    {
        if (result.Tokens.Count == 0)
        {
            return null;
        }

        string text = result.Tokens[^1].Value;
        if (Uri.TryCreate(text, UriKind.Absolute, out Uri? uri) && uri.Scheme is "mqtt" or "mqtts" && uri.Host.Length > 0)
        {
            return uri;
        }

        result.AddError("--broker must be mqtt://[user:password@]HOST:PORT or mqtts://…; the value given is not.");
        return null;
    }

    private readonly record struct TopicPair(string Order, string State);
}
