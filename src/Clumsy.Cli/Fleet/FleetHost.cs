using System.Collections.Concurrent;
using System.Net;
using Clumsy.Vda5050;
using ClumsyCore;
using MQTTnet.Server;

namespace Clumsy.Sim.Fleet;

/// <summary>
/// A fleet of simulated VDA 5050 vehicles on one MQTT broker (the embedded MQTTnet broker on
/// 127.0.0.1, or an external one): vehicle i starts at (0, 3·(i−1)) m heading +x (or where the map
/// puts it), each with its own MQTT client and last will, all on one <see cref="SimulatedFloor"/>, so
/// they see each other as obstacles, and all their edges' DriveTasks on one shared
/// <see cref="DriveTaskScheduler"/> (one worker, 400 µs tolerance: a fleet's ticks are batched into few
/// wake-ups, and no vehicle has raised threads of its own that a garbage collection would wait for).
/// Disposing publishes OFFLINE for every vehicle, then stops them.
/// </summary>
/// <remarks>
/// <para>The embedded broker is stopped only after it has seen every vehicle disconnect: a
/// vehicle's disconnect returns once its DISCONNECT is on the socket, and a broker stopped before
/// it has read it closes the connection as a broken one and publishes the vehicle's will
/// (CONNECTIONBROKEN, retained) after its OFFLINE.</para>
/// <para><b>Threads.</b> Start and dispose once each, from any thread.</para>
/// </remarks>
internal sealed class FleetHost : IAsyncDisposable
{
    /// <summary>How long disposing waits for the embedded broker to see one vehicle's disconnect.</summary>
    private static readonly TimeSpan DisconnectSeenTimeout = TimeSpan.FromSeconds(5);

    private readonly List<(SimulatedVehicle Sim, Vda5050Vehicle Vehicle, Vda5050MqttClient Mqtt)> _members = [];

    /// <summary>The floor the vehicles share: each sees the others with its obstacle sensor.</summary>
    private readonly SimulatedFloor _floor = new();
    private readonly ConcurrentDictionary<string, TaskCompletionSource> _leaving = new(StringComparer.Ordinal);
    private MqttServer? _server;
    private DriveTaskScheduler? _scheduler;
    private VirtualTimePacer? _pacer;

    private FleetHost(FleetOptions options)
    {
        Options = options;
        if (options.VirtualTime)
        {
            Clock = DriveClock.CreateVirtual();
        }
    }

    /// <summary>What runs.</summary>
    public FleetOptions Options { get; }

    /// <summary>The broker's host, as the vehicles reach it.</summary>
    public string Host { get; private set; } = "127.0.0.1";

    /// <summary>The broker's port.</summary>
    public int Port { get; private set; }

    /// <summary>The vehicles: each one's simulated body and its VDA 5050 vehicle (for the dashboard).</summary>
    public IReadOnlyList<(SimulatedVehicle Sim, Vda5050Vehicle Vehicle)> Vehicles => _members.Select(m => (m.Sim, m.Vehicle)).ToList();

    /// <summary>The clock the vehicles run on: real time, or with <see cref="FleetOptions.VirtualTime"/> a paced virtual clock.</summary>
    public DriveClock Clock { get; } = DriveClock.RealTime;

    /// <summary>The vehicles' MQTT clients.</summary>
    public IReadOnlyList<Vda5050MqttClient> Clients => _members.Select(m => m.Mqtt).ToList();

    /// <summary>Starts the broker (unless external) and the vehicles.</summary>
    /// <param name="options">What to run.</param>
    /// <param name="cancellationToken">Abandons the start.</param>
    /// <returns>The running fleet.</returns>
    public static async Task<FleetHost> StartAsync(FleetOptions options, CancellationToken cancellationToken)
    {
        var host = new FleetHost(options);
        try
        {
            await host.StartCoreAsync(cancellationToken).ConfigureAwait(false);
            return host;
        }
        catch
        {
            await host.DisposeAsync().ConfigureAwait(false);
            throw;
        }
    }

    /// <summary>
    /// Publishes OFFLINE for every vehicle, disconnects, stops the vehicles and, once it has seen
    /// every vehicle go, the embedded broker.
    /// </summary>
    /// <returns>When everything is stopped.</returns>
    public async ValueTask DisposeAsync()
    {
        List<Task> seen = [];
        foreach ((SimulatedVehicle sim, Vda5050Vehicle vehicle, Vda5050MqttClient mqtt) in _members)
        {
            var left = new TaskCompletionSource(TaskCreationOptions.RunContinuationsAsynchronously);
            _leaving[mqtt.ClientId] = left;
            await mqtt.DisposeAsync().ConfigureAwait(false);
            if (_server is not null)
            {
                seen.Add(DisconnectSeenAsync(_server, mqtt.ClientId, left.Task));
            }

            vehicle.Dispose();
            sim.Dispose();
        }

        _members.Clear();
        _scheduler?.Dispose();
        _scheduler = null;
        _pacer?.Dispose();
        _pacer = null;
        await Task.WhenAll(seen).ConfigureAwait(false);
        if (_server is not null)
        {
            await DeliveredAsync(_server).ConfigureAwait(false);
            await _server.StopAsync().ConfigureAwait(false);
            _server.Dispose();
            _server = null;
        }
    }

    /// <summary>
    /// Waits (at most <see cref="DisconnectSeenTimeout"/>) until the embedded broker has handed every
    /// queued message to its clients: the last vehicle's OFFLINE is still queued for a master's session
    /// when that vehicle's disconnect is seen, and stopping the broker then loses it (seen in one run
    /// in five of the SIGTERM test). Then a moment more for the last write to leave the socket.
    /// </summary>
    private static async Task DeliveredAsync(MqttServer server)
    {
        var bound = System.Diagnostics.Stopwatch.StartNew();
        while (bound.Elapsed < DisconnectSeenTimeout)
        {
            IList<MqttSessionStatus> sessions = await server.GetSessionsAsync().ConfigureAwait(false);
            if (sessions.All(x => x.PendingApplicationMessagesCount == 0))
            {
                break;
            }

            await Task.Delay(10).ConfigureAwait(false);
        }

        await Task.Delay(50).ConfigureAwait(false);
    }

    /// <summary>
    /// Waits until the embedded broker no longer has the client connected, i.e. it has read the
    /// client's DISCONNECT and discarded its will (or the client was not connected at all), or
    /// <see cref="DisconnectSeenTimeout"/> passed.
    /// </summary>
    private static async Task DisconnectSeenAsync(MqttServer server, string clientId, Task left)
    {
        IList<MqttClientStatus> clients = await server.GetClientsAsync().ConfigureAwait(false);
        if (!clients.Any(c => c.Id == clientId))
        {
            return;
        }

        try
        {
            await left.WaitAsync(DisconnectSeenTimeout).ConfigureAwait(false);
        }
        catch (TimeoutException)
        {
            // the broker never saw it go: it is stopped anyway
        }
    }

    /// <summary>
    /// An MQTT 5.0 client that leaves its id empty gets one from the broker (5.0 §3.1.3.1: the server may
    /// allow it and then assigns one); MQTTnet's server refuses it otherwise ("Client Identifier not
    /// valid"), which is what <c>mosquitto_sub -V mqttv5</c> got. MQTTnet assigns ids to 5.0 clients only:
    /// a 3.1.1 client (mosquitto_sub's default) must name itself (<c>-i NAME</c>), as the README's commands do.
    /// </summary>
    private static Task AssignClientIdentifier(ValidatingConnectionEventArgs e)
    {
        if (string.IsNullOrEmpty(e.ClientId))
        {
            e.AssignedClientIdentifier = "auto-" + Guid.NewGuid().ToString("N");
        }

        return Task.CompletedTask;
    }

    /// <summary>The embedded broker removed a connection (after deciding whether to send its will).</summary>
    private Task OnClientDisconnected(ClientDisconnectedEventArgs e)
    {
        if (_leaving.TryGetValue(e.ClientId, out TaskCompletionSource? left))
        {
            left.TrySetResult();
        }

        return Task.CompletedTask;
    }

    private async Task StartCoreAsync(CancellationToken ct)
    {
        // The broker: host, port, TLS and credentials from the URI (one parser, in the library), and
        // the private CA when one is given; the embedded broker otherwise.
        Vda5050MqttOptions broker;
        if (Options.Broker is { } uri)
        {
            broker = Vda5050MqttOptions.FromBrokerUri(uri);
            if (Options.CaCertificateFile is { } ca)
            {
                broker = broker.WithCaCertificateFile(ca);
            }

            Host = broker.Host;
            Port = broker.Port;
        }
        else
        {
            Port = Options.BrokerPort;
            broker = new Vda5050MqttOptions { Host = Host, Port = Port };
            _server = new MqttServerFactory().CreateMqttServer(new MqttServerOptionsBuilder()
                .WithDefaultEndpoint()
                .WithDefaultEndpointBoundIPAddress(IPAddress.Loopback)
                .WithDefaultEndpointPort(Port)
                .Build());
            _server.ValidatingConnectionAsync += AssignClientIdentifier;
            _server.ClientDisconnectedAsync += OnClientDisconnected;
            await _server.StartAsync().ConfigureAwait(false);
        }

        if (Clock.IsVirtual)
        {
            _pacer = VirtualTimePacer.Start(Clock, Options.Pace);
        }

        _scheduler = DriveTaskScheduler.Create(Clock, workers: 1, name: "fleet", tolerance: TimeSpan.FromMicroseconds(400));
        for (int i = 0; i < Options.Serials.Count; i++)
        {
            string serial = Options.Serials[i];
            FleetStart start = Options.Map?.StartOf(serial) ?? new FleetStart(serial, 0, 3 * i, 0);
            var sim = new SimulatedVehicle(serial, Clock, new SimulatedVehicleOptions
            {
                StartX = start.X * 1000,
                StartY = start.Y * 1000,
                StartHeading = start.Theta,
                Seed = i,
            });
            _floor.Add(sim);
            if (Options.WatchdogTimeout is { } timeout)
            {
                sim.Timeout = timeout;
            }

            var vehicle = new Vda5050Vehicle(sim, new Vda5050VehicleOptions
            {
                Manufacturer = Options.Manufacturer,
                SerialNumber = serial,
                Capabilities = new VehicleCapabilities { MapId = Options.Map?.MapId ?? Options.MapId },
                Scheduler = _scheduler,
            });
            var mqtt = new Vda5050MqttClient(vehicle, broker with
            {
                InterfaceName = Options.InterfaceName,
                ProtocolVersion = Options.ProtocolVersion,
            });
            _members.Add((sim, vehicle, mqtt));
            await mqtt.StartAsync(ct).ConfigureAwait(false);
        }
    }
}
